"""The reproduction cases: which config, which averaging, which paper values with which bands.

A ``ReproductionCase`` names a config of ``configs/reproduction/``, the averaging window and
the h_g values of the paper's protocol (Sec. II C, Appendix B), and the paper's values with the
agreement bands that were fixed before any run (``PAPER_VALUES``; docs/decisions.md). The quick
form is the same chain on a small box and a short window: its records check the plumbing
(conservation of the grain volume through the upscaling, the flux seen two ways), not the
physics.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

PAPER = "Fry et al., Phys. Rev. Fluids 9, 024304 (2024)"


@dataclass(frozen=True)
class PaperValue:
    """A value the paper reports for its reference case, and how close a run must come.

    ``kind`` is a record kind of ``bedload.validation`` ("absolute", "relative", "bound");
    ``tolerance`` None means the value is shown beside the measurement without a band (the
    paper gives no uncertainty and no band was set for it)."""

    quantity: str
    value: float
    source: str
    kind: str = "absolute"
    tolerance: float | None = None


PAPER_VALUES = (
    PaperValue("beta", 1.71, f"{PAPER}, Sec. IV B 1 and Fig. 7 (case A)", "absolute", 0.15),
    PaperValue("eta_eq_f at phi = 0.3", 1.84, f"{PAPER}, Sec. IV B 1 (h_g = d), in units of eta_f",
               "relative", 0.15),
    PaperValue("eta_eq_m at phi = 0.3", 2.67, f"{PAPER}, Sec. IV B 3 (h_g = d), in units of eta_f",
               "relative", 0.15),
    PaperValue("phi_c", 0.615, f"{PAPER}, eq. (37) and Fig. 10(a)", "absolute", 0.015),
    PaperValue("b", 0.7, f"{PAPER}, eq. (37) and Fig. 10(a)"),
    PaperValue("mu1", 0.23, f"{PAPER}, eq. (38) and Fig. 10(b)", "absolute", 0.05),
    PaperValue("mu2", 0.8, f"{PAPER}, eq. (38), case Re_p = 1, theta = 0.67", "absolute", 0.1),
    PaperValue("sqrt_k0", 0.15, f"{PAPER}, eq. (38), case Re_p = 1, theta = 0.67"),
    PaperValue("phi_m", 0.622, f"{PAPER}, eq. (30) and Fig. 14(b)"),
    PaperValue("max |zeta_b^{f,y}| / (rho_f g) away from the walls", 0.073,
               f"{PAPER}, Sec. IV A and Fig. 4", "bound", 0.073),
    PaperValue("max granular velocity / (Gamma d)", 0.58,
               f"{PAPER}, Sec. II C (d/dx = 10; 19 % above its d/dx = 20 result)"),
    PaperValue("phi at the static-zone edge K = 1e-5", 0.601, f"{PAPER}, Sec. IV B 2"),
)
"""The paper's values for its reference case (Re_p = 1, θ = 0.67) and the bands of the
reproduction issue, fixed before the runs (docs/decisions.md)."""


QUICK_OVERRIDES: dict[str, dict[str, Any]] = {
    "run": {"t_end": 6.0, "snapshot_interval": 0.5, "series_interval": 0.1,
            "checkpoint_interval": 2.0, "keep_checkpoints": [3.0]},
    "geometry": {"box": [3.0, 6.0, 3.0], "fluid_thickness": 3.0},
    "particles": {"count": 20},
    "grid": {"cells_per_d": 4},
    "init": {"couette_max_time": 2.0},
}
"""The quick form's scene: the case's physics on a 3 × 6 × 3 d box with 20 grains at d/Δx = 4,
released for 6/Γ̇ after at most 2/Γ̇ of fixed-bed flow, its state at t = 3 kept (about a
minute on 2 cores)."""

QUICK_REFINED_OVERRIDES: dict[str, dict[str, Any]] = {
    **QUICK_OVERRIDES,
    "run": {**QUICK_OVERRIDES["run"], "keep_checkpoints": []},
    "grid": {"cells_per_d": 6},
}
"""The quick form of a refined segment: the quick scene at d/Δx = 6 from its source's t = 3."""


@dataclass(frozen=True)
class ReproductionCase:
    """One reproduction: a config, its averaging protocol and its quick form."""

    name: str
    config: str
    """Path of the config, relative to the repository root."""
    resolution: int
    title: str
    window: tuple[float, float] = (550.0, 1300.0)
    samples: int = 150
    hg: tuple[float, ...] = (1.0, 0.5, 0.25, 0.1)
    paper_values: tuple[PaperValue, ...] = PAPER_VALUES
    quick_window: tuple[float, float] = (2.0, 6.0)
    quick_samples: int = 9
    quick_hg: tuple[float, ...] = (1.0, 0.5)
    quick_overrides: dict[str, dict[str, Any]] = field(default_factory=lambda: QUICK_OVERRIDES)
    start_from: tuple[str, float] | None = None
    """(source case, time): start from the source case's checkpoint kept at that time (the
    source's config keeps it, ``[run] keep_checkpoints``) instead of initialising."""
    quick_start: float = 3.0
    """The source's kept time in the quick form."""
    readings: dict[str, str] = field(default_factory=dict)
    """Per banded quantity, what explains a value outside its band, pointing to measurements on
    the page or in the validation records (shown only while that value is outside)."""

    @property
    def validation_name(self) -> str:
        """The name of its records: ``reproduction_<case>`` (the case name ends in ``_dx<N>``)."""
        return f"reproduction_{self.name}"

    def config_path(self) -> Path:
        return repository_root() / self.config


def repository_root() -> Path:
    """The source checkout this package runs from (configs/ and docs/ live there)."""
    return Path(__file__).resolve().parents[3]


CASES = {
    case.name: case
    for case in (
        ReproductionCase(
            "rep1_theta067_dx5", "configs/reproduction/rep1_theta067_dx5.toml", 5,
            "Reference case Re_p = 1, θ = 0.67 at d/Δx = 5 (full protocol)",
            readings={
                "phi_c": "φ_m (below) agrees with the paper's φ_c within this band: the profile "
                "reaches the paper's plateau at small K. But it falls faster than eq. (37) at "
                "large K (the granular figure), and with φ_c and b both free the fit raises them "
                "together; their 95 % intervals span most of the physical range. This run's "
                "profile does not determine the two parameters separately.",
                "mu2": "The 95 % interval contains the paper's μ₂. At d/Δx = 5 the grains move "
                "faster than at the paper's resolution (the maximum granular velocity below, "
                "against the paper's at d/Δx = 10, itself above its d/Δx = 20 value), as the IBM's "
                "drag is low at this resolution (ibm_periodic_array at d/Δx = 5, "
                "docs/validation.md); μ(K) at large K reads that fast, dilute top of the bed. The "
                "d/Δx = 10 segment tests this.",
                "max |zeta_b^{f,y}| / (rho_f g) away from the walls": "Just above the paper's "
                "bound, which is its d/Δx = 10 value. At d/Δx = 5 the planes are d/5 apart and the "
                "steep stress gradients at the bed surface have half the paper's points. A "
                "conjecture until the d/Δx = 10 segment gives its own value.",
            },
        ),
        ReproductionCase(
            "rep1_theta067_dx10_from_dx5", "configs/reproduction/rep1_theta067_dx10_from_dx5.toml",
            10, "Reference case at d/Δx = 10 from the d/Δx = 5 state at t = 550/Γ̇",
            window=(600.0, 750.0), samples=31, quick_window=(4.0, 6.0), quick_samples=5,
            quick_overrides=QUICK_REFINED_OVERRIDES, start_from=("rep1_theta067_dx5", 550.0),
        ),
    )
}
"""Every reproduction case by name."""
