"""The Table II comparison (Sec. IV B 4, Fig. 16): each mixture model against the measured
eta_eq_m at every point of one or several cases.

The points are those of the fits (``fits.select_points``: static zone and near-wall points
out) with 0.01 <= phi < min(phi_c, phi_m), where every model of Table II is finite (BGP, F and
FLBC diverge at phi_c, KD at phi_m); phi < 0.01 is pure fluid, where every model is 1. For each
model, on all these points and on those with eta_eq_m / eta_f <= 10 (the paper's "moderate
phi", Fig. 16(d)):

- ``rms_log10``: the root mean square of log10(model / measured), in decades;
- ``within``: the share of points with 1/2 <= model / measured <= 2 (Fig. 16's dashed lines);
- ``case_spread``: the standard deviation over cases of each case's mean log10(model /
  measured), the case-to-case dispersion the paper says model F reduces (None below 2 cases).

The models are evaluated with a set of parameters (``ModelParameters``): the paper's (Table II
and its caption; the defaults) or those fitted across the cases of a sweep.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from bedload.errors import BedloadError
from bedload.rheology import fits, laws
from bedload.rheology.profiles import Profiles

PHI_MIN = fits.BETA_PHI[0]
"""Below this phi the mixture is pure fluid (every model is 1): left out."""

DISCREPANCY = laws.PAPER["discrepancy_ratio"]
MODERATE_ETA = laws.PAPER["moderate_eta_m"]
RANGES = ("all", "moderate")
"""Point sets: every point of the window, and those with eta_eq_m <= ``MODERATE_ETA``."""


@dataclass(frozen=True)
class ModelParameters:
    """Parameters of the four models of Table II: beta of each case from eq. (51) with
    (beta0, a), mu_eq^p(phi) of eq. (39) and F of eqs. (56)-(57) with ``granular``, phi_m of
    KD (eq. 30), alpha of eq. (56). Defaults: the paper's (Table II and its caption)."""

    granular: laws.GranularParams = field(default_factory=laws.GranularParams)
    beta0: float = laws.PAPER["beta0"]
    a: float = laws.PAPER["a"]
    phi_m: float = laws.PAPER["phi_m_kd"]
    alpha: float = laws.PAPER["alpha"]

    def beta(self, p: Profiles) -> float:
        """beta of eq. (51) for the case of ``p``."""
        return float(laws.beta_from_re_theta(p.re_p, p.theta, p.density_ratio, self.beta0, self.a))

    def to_json(self) -> dict[str, float]:
        return {**asdict(self.granular), "beta0": self.beta0, "a": self.a, "phi_m": self.phi_m,
                "alpha": self.alpha}


def _scores(log_ratio: list[np.ndarray]) -> dict[str, Any]:
    kept = [r for r in log_ratio if r.size]
    pooled = np.concatenate(kept) if kept else np.empty(0)
    if pooled.size == 0:
        return {"n_points": 0, "n_cases": 0, "rms_log10": None, "within": None, "case_spread": None}
    means = np.array([float(np.mean(r)) for r in kept])
    bound = float(np.log10(DISCREPANCY))
    return {"n_points": int(pooled.size), "n_cases": len(kept),
            "rms_log10": float(np.sqrt(np.mean(pooled**2))),
            "within": float(np.mean(np.abs(pooled) <= bound * (1 + 1e-12))),
            "case_spread": float(np.std(means, ddof=1)) if means.size > 1 else None}


def compare_models(cases: Sequence[Profiles], parameters: ModelParameters | None = None,
                   errors: list[str] | None = None) -> dict[str, Any]:
    """Scores of every model of Table II on the points of ``cases`` (module docstring) with
    ``parameters`` (None: the paper's). A case
    whose points cannot be read is left out with a line in ``errors`` (a ``BedloadError`` if
    ``errors`` is None); a ``BedloadError`` if no case has a point."""
    parameters = parameters or ModelParameters()
    hi = min(parameters.granular.phi_c, parameters.phi_m) * (1.0 - 1e-9)
    ratios: dict[str, dict[str, list[np.ndarray]]] = {m: {r: [] for r in RANGES} for m in laws.TABLE_II}
    used = []
    for p in cases:
        try:
            pts = fits.select_points(p, ("phi", "eta_eq_m"), "Table II comparison", (PHI_MIN, hi),
                                     positive=("eta_eq_m",), correlation_length=0.0)
        except BedloadError as exc:
            if errors is None:
                raise
            errors.append(f"Table II comparison: {exc}")
            continue
        phi, measured = pts.columns["phi"], pts.columns["eta_eq_m"]
        models = laws.table2_models(phi, p.re_p, parameters.beta(p), p.density_ratio,
                                    parameters.alpha, parameters.granular, parameters.phi_m)
        moderate = measured <= MODERATE_ETA
        for name, predicted in models.items():
            log_ratio = np.log10(predicted / measured)
            ratios[name]["all"].append(log_ratio)
            ratios[name]["moderate"].append(log_ratio[moderate])
        used.append(p.source)
    if not used:
        raise BedloadError("Table II comparison: no case with points in "
                           f"{PHI_MIN:g} <= phi < {hi:.4g}")
    return {"parameters": parameters.to_json(), "phi": [PHI_MIN, hi], "moderate_eta_m": MODERATE_ETA,
            "discrepancy_ratio": DISCREPANCY, "cases": used,
            "models": {m: {r: _scores(ratios[m][r]) for r in RANGES} for m in laws.TABLE_II}}
