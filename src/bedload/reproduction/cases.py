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

from bedload.data import PublishedValue, published, published_for_case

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


REFERENCE_CASE = (1.0, 0.67)
"""(Re_p, θ) of the paper's reference case."""


def _row(key: str) -> PublishedValue:
    """Row ``key`` of the paper's values file (``bedload.data.PAPER_VALUES_FILE``): the
    reference case's own row if it has one, else the all-case row (``KeyError`` if neither)."""
    return published_for_case(key, *REFERENCE_CASE) or published(key)


def _printed(quantity: str, key: str, kind: str = "absolute",
             tolerance: float | None = None) -> PaperValue:
    """``quantity`` with the value and source of row ``key``."""
    row = _row(key)
    return PaperValue(quantity, row.value, f"{PAPER}, {row.source}", kind, tolerance)


def _largest_granular_velocity() -> PaperValue:
    """The paper prints the largest velocity difference between its resolution cases and its
    share of case A's largest granular velocity (Appendix A); the velocity is their ratio."""
    difference, share = _row("u_p_max_difference"), _row("u_p_max_difference_share")
    return PaperValue("max granular velocity / (Gamma d)", difference.value / share.value,
                      f"{PAPER}, Appendix A: {difference.value:g} Gamma d, about "
                      f"{share.value:.0%} of case A's largest granular velocity (d/dx = 10)")


PAPER_VALUES = (
    _printed("beta", "beta", "absolute", 0.15),
    _printed("eta_eq_f at phi = 0.3", "eta_eq_f_phi03", "relative", 0.15),
    _printed("eta_eq_m at phi = 0.3", "eta_eq_m_phi03", "relative", 0.15),
    _printed("phi_c", "phi_c", "absolute", 0.015),
    _printed("b", "b"),
    _printed("mu1", "mu1", "absolute", 0.05),
    _printed("mu2", "mu2_case_a", "absolute", 0.1),
    _printed("sqrt_k0", "sqrt_k0_case_a"),
    _printed("phi_m", "phi_m_mean"),
    _printed("max |zeta_b^{f,y}| / (rho_f g) away from the walls", "zeta_b_fy_max", "bound",
             _row("zeta_b_fy_max").value),
    _largest_granular_velocity(),
    _printed("phi at the static-zone edge K = 1e-5", "phi_static_edge"),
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
    beside: str | None = None
    """Another case this one repeats with a different numerical scheme: the page compares the
    two runs quantity by quantity (``report.beside_table``)."""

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
                "docs/validation.md); μ(K) at large K reads that fast, dilute top of the bed. At "
                "d/Δx = 10 (the segment below) μ₂ is within its band.",
                "max |zeta_b^{f,y}| / (rho_f g) away from the walls": "Just above the paper's "
                "bound, which is its d/Δx = 10 value. At d/Δx = 5 the planes are d/5 apart and the "
                "steep stress gradients at the bed surface have half the paper's points; at "
                "d/Δx = 10 (the segment below) the value is within the bound.",
            },
        ),
        ReproductionCase(
            "rep1_theta067_dx5_fast", "configs/reproduction/rep1_theta067_dx5_fast.toml", 5,
            "Reference case at d/Δx = 5 at the longest stable time step (factored viscous, CFL 1)",
            beside="rep1_theta067_dx5",
            readings={
                "phi_c": "As in rep1_theta067_dx5: φ_m (below) is near the paper's φ_c while φ_c "
                "and b, both free, rise together and their 95 % intervals span most of the "
                "physical range.",
                "max |zeta_b^{f,y}| / (rho_f g) away from the walls": "Half as large again as at "
                "the default time step (the comparison below), with the grains faster and the flux "
                "higher: the time step, not the resolution, moves it here. The forcing's slip "
                "grows with Δt (docs/ibm.md), which lowers the drag on the moving grains; what "
                "part of the balance error that accounts for is not measured.",
            },
        ),
        ReproductionCase(
            "rep1_theta067_dx5_converged", "configs/reproduction/rep1_theta067_dx5_converged.toml", 5,
            "Reference case at d/Δx = 5 with the converged forcing (CAPPED_HYDRO_SCHEME's "
            "forcing, the paper's α profile) at the longest stable time step (factored viscous, "
            "CFL 1)",
            beside="rep1_theta067_dx5",
            readings={
                "beta": "Its 95 % interval contains the paper's β and it agrees with "
                "rep1_theta067_dx5's (the comparison below), whose interval is several times "
                "narrower: the window does not fix this run's β to the band's width. What differs "
                "between the two runs is the bed, not the fluid's law: the grain flux and φ_m "
                "differ at the 5 % level (below; docs/notes/2026-12-21-converged-reproduction.md).",
                "phi_c": "As in rep1_theta067_dx5: φ_c and b, both free, rise together and their "
                "95 % intervals span most of the physical range. Here φ_m (below) is also below "
                "the paper's φ_c and the other run's φ_m: this forcing's bed creeps at a lower "
                "solid fraction.",
                "mu1": "Its 95 % interval is many times the band and contains the paper's μ₁; "
                "it agrees with rep1_theta067_dx5's, which is inside the band: this run's μ(K) "
                "does not fix μ₁.",
                "max |zeta_b^{f,y}| / (rho_f g) away from the walls": "As in rep1_theta067_dx5: "
                "just above the paper's bound, which is its d/Δx = 10 value; at d/Δx = 5 the "
                "steep stress gradients at the bed surface have half the paper's points.",
            },
        ),
        ReproductionCase(
            "rep1_theta067_dx5_converged_lubricated",
            "configs/reproduction/rep1_theta067_dx5_converged_lubricated.toml", 5,
            "Reference case at d/Δx = 5 with the converged forcing of rep1_theta067_dx5_converged "
            "and the resolved-gap lubrication below one cell",
            beside="rep1_theta067_dx5_converged",
            readings={
                "phi_c": "As in the other d/Δx = 5 runs: φ_c and b, both free, rise together and "
                "their 95 % intervals span most of the physical range; φ_m (below) is between "
                "the unlubricated converged run's and the bedload scheme's.",
                "mu2": "Just outside the band; its 95 % interval contains the paper's μ₂ and it "
                "agrees with the unlubricated run's (the comparison below), which is inside: "
                "this run's μ(K) does not fix μ₂ to the band's width.",
                "max |zeta_b^{f,y}| / (rho_f g) away from the walls": "Higher than in the "
                "unlubricated runs, as are the other balance errors below, the particle phase's "
                "in x most. This run's file has the lubrication forces, which act between "
                "grains, in neither its contact list nor its contact moment, from which the "
                "particle stress is upscaled (a file of this version lists them, docs/hdf5.md), so the "
                "particle balance misses their stress; how much of the fluid balance's error "
                "follows from the same omission is not separated.",
            },
        ),
        ReproductionCase(
            "rep1_theta067_dx10_from_dx5", "configs/reproduction/rep1_theta067_dx10_from_dx5.toml",
            10, "Reference case at d/Δx = 10 from the d/Δx = 5 state at t = 550/Γ̇",
            window=(600.0, 750.0), samples=31, quick_window=(4.0, 6.0), quick_samples=5,
            quick_overrides=QUICK_REFINED_OVERRIDES, start_from=("rep1_theta067_dx5", 550.0),
            readings={
                "beta": "Not the window: over the same window [600, 750]/Γ̇ the d/Δx = 5 run's "
                "β is within the band (`bedload reproduce rep1_theta067_dx5 --no-run --window "
                "600 750` on a copy of its run file), with the same h_g and fit range. So β rises "
                "with the resolution here, away from the paper's d/Δx = 10 value; η^f and η^m at "
                "φ = 0.3 stay within their bands, so the fit differs in the dense range. The last "
                "14/Γ̇ of the window ran at half the scene's Δt (the config changes above; "
                "docs/notes/2026-12-21-dx10-segment-blowup.md); what that part contributes is not "
                "measured.",
                "phi_c": "As at d/Δx = 5: φ_m (below) agrees with the paper's φ_c within this "
                "band, while φ_c and b, both free, rise together and their 95 % intervals span "
                "most of the physical range: this window's profile does not determine them "
                "separately.",
                "mu1": "Its 95 % interval is several times the band and contains the paper's "
                "μ₁; over the same window the d/Δx = 5 run's μ₁ is just inside the band. The "
                "window's 31 snapshots do not fix μ₁ to the band's width.",
            },
        ),
    )
}
"""Every reproduction case by name."""
