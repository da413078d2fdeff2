"""Where the bouncing sphere fails: its dependence on the fluid step (docs/ibm.md).

``ibm_bouncing_sphere`` runs every bounce at Δt = 0.02 d/u_in, and at St = 27 its e_wet/e_dry
is about twice the experiments'. This case records how that number moves with the fluid step
and whether the contact's own time resolution is the cause. The St = 27 bounce is run with the
paper's scheme and its lubrication (eq. D1):

- at d/Δx = 10 for Δt = 0.02, 0.01, 0.005, 0.0025 and 0.00125 d/u_in, with t_col = 0.02 d/u_in
  (the contact spans one to sixteen fluid steps);
- at d/Δx = 5 for Δt = 0.02, 0.01 and 0.005, once with t_col = 0.02 and once with the contact
  stretched to t_col = 0.1 d/u_in (five to twenty fluid steps). The stretched contact is the
  remedy of Kempe & Fröhlich (2012), J. Fluid Mech. 709, 445, for a contact shorter than a
  fluid step.

- at d/Δx = 10 for the same Δt with the converged forcing and the enclosed fluid (``FORMS``,
  suffix ``_enclosed``): the mass source that makes the force of a sphere near a wall
  independent of Δt (``ibm_wall_approach``).

Every record compares with the fit of ``ibm_bouncing_sphere``, within its tolerance (±0.1),
and keeps the closest approach to the wall (``closest_gap`` in d; negative: the sphere touched).
Wherever the records of one resolution change with Δt by more than that tolerance, the case's
d/Δx = 10 result is not converged in time. The quick form is the two contact durations at
d/Δx = 5 and Δt = 0.02.

``ibm_converged_bounce`` is issue 14's gate 4 for the converged forcing in its bed form
(``CAPPED_HYDRO_SCHEME``, with its retraction c_r): at d/Δx = 10, St = 10, 27 and 152, Δt = 0.02,
0.01 and 0.005 d/u_in, with the resolved-gap lubrication below δ_c = Δx and with eq. (D1) to
R/2, e_wet/e_dry within ±0.1 of the fit (``ibm_bouncing_sphere``'s tolerance) and its spread
over the three Δt below 0.03 (max − min). St = 10 is not one of Gondret's trajectory cases: it
runs at the St = 27 case's density ratio (Re = 9 St/r).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from bedload.coupling import CAPPED_HYDRO_SCHEME, ENCLOSED_SCHEME, CouplingParameters
from bedload.validation import Record, compare, validation_case
from bedload.validation.cases.ibm import (
    BOUNCE_CASES,
    BOUNCE_SOURCE,
    BOUNCE_T_COL,
    BOUNCE_TOLERANCE,
    bounce_run,
)

CASE = "ibm_bounce_time_step"
STOKES = 27.0
STRETCHED_T_COL = 0.1
"""d/u_in: the contact stretched over several fluid steps (Kempe & Fröhlich 2012)."""
FORMS = {"paper": ("", CouplingParameters()),
         "enclosed": ("_enclosed", ENCLOSED_SCHEME)}
"""The coupling schemes run, by name: (suffix of their quantities, parameters)."""


@validation_case(
    CASE,
    title="Bouncing sphere at St = 27: e_wet/e_dry against the fluid step and the contact duration",
    reference_source=BOUNCE_SOURCE,
    tolerance_note="absolute 0.1 in e_wet/e_dry, that of ibm_bouncing_sphere (not widened)",
    topic="ibm",
    quick={"runs": {5: {"dt": [0.02], "t_col": [BOUNCE_T_COL, STRETCHED_T_COL]}}},
    full={"runs": {10: {"dt": [0.02, 0.01, 0.005, 0.0025, 0.00125], "t_col": [BOUNCE_T_COL],
                        "forms": ["paper", "enclosed"]},
                   5: {"dt": [0.02, 0.01, 0.005], "t_col": [BOUNCE_T_COL, STRETCHED_T_COL]}}},
)
def bounce_time_step(form: Mapping[str, Any]) -> list[Record]:
    """``runs``: per d/Δx, the fluid steps Δt and the contact durations t_col, both in d/u_in,
    and the ``FORMS`` (the paper's scheme alone where none are named)."""
    reynolds = BOUNCE_CASES[STOKES]
    records = []
    for cells, run in form["runs"].items():
        for suffix, params in (FORMS[name] for name in run.get("forms", ["paper"])):
            for t_col, dt in ((t, d) for t in run["t_col"] for d in run["dt"]):
                result = bounce_run(STOKES, reynolds, cells, replace(params, lubrication=True),
                                    dt=dt, t_col=t_col)
                records.append(compare(
                    CASE, f"e_wet/e_dry (St={STOKES:g}, Δt={dt:g}, t_col={t_col:g}){suffix}", "absolute",
                    result.e_wet / 0.97, math.exp(-35.0 / result.stokes_impact), BOUNCE_TOLERANCE,
                    BOUNCE_SOURCE, resolution=cells, wall_s=result.wall_s,
                    parameters={"dt": dt, "t_col": t_col, "stokes_impact": result.stokes_impact,
                                "approach_velocity": result.approach,
                                "closest_gap": result.closest_gap, "reynolds": reynolds,
                                "problem": result.problem or ""},
                ))
    return records


CONVERGED_CASE = "ibm_converged_bounce"
CONVERGED_SPREAD = 0.03
"""Largest max − min of e_wet/e_dry over the time steps (issue 14, gate 4)."""
CONVERGED_LUBRICATION = {"resolved-gap": 1.0, "D1": 0.0}
"""Lubrication form: cut-off δ_c in Δx (0 = eq. D1 to R/2)."""


def bounce_reynolds(stokes: float) -> float:
    """Re of a bounce at ``stokes``: Gondret's case where there is one, else at the St = 27
    case's density ratio r = 9 St/Re."""
    if stokes in BOUNCE_CASES:
        return BOUNCE_CASES[stokes]
    return 9.0 * stokes / (9.0 * STOKES / BOUNCE_CASES[STOKES])


@validation_case(
    CONVERGED_CASE,
    title="Converged forcing (CAPPED_HYDRO_SCHEME) with lubrication: the bounce at St = 10, 27 "
    "and 152 against the fluid step",
    reference_source=BOUNCE_SOURCE,
    tolerance_note=f"absolute {BOUNCE_TOLERANCE:g} in e_wet/e_dry (ibm_bouncing_sphere's) and a "
    f"spread over Δt below {CONVERGED_SPREAD:g} (issue 14, gate 4)",
    topic="ibm",
    quick={"cells_per_d": 5, "stokes": [27.0], "dt": [0.02, 0.01], "lubrication": ["resolved-gap"]},
    full={"cells_per_d": 10, "stokes": [10.0, 27.0, 152.0], "dt": [0.02, 0.01, 0.005],
          "lubrication": ["resolved-gap", "D1"]},
)
def converged_bounce(form: Mapping[str, Any]) -> list[Record]:
    """Per lubrication form and St: one record per Δt and the spread over the Δt."""
    cells, records = form["cells_per_d"], []
    params = replace(CAPPED_HYDRO_SCHEME, lubrication=True)
    for lubrication in form["lubrication"]:
        cutoff = CONVERGED_LUBRICATION[lubrication]
        for stokes in form["stokes"]:
            reynolds, ratios = bounce_reynolds(stokes), []
            for dt in form["dt"]:
                result = bounce_run(stokes, reynolds, cells, params, cutoff=cutoff, dt=dt)
                ratios.append(result.e_wet / 0.97)
                records.append(compare(
                    CONVERGED_CASE, f"e_wet/e_dry (St={stokes:g}, Δt={dt:g}), {lubrication}",
                    "absolute", ratios[-1], math.exp(-35.0 / result.stokes_impact),
                    BOUNCE_TOLERANCE, BOUNCE_SOURCE, resolution=cells, wall_s=result.wall_s,
                    parameters={"dt": dt, "lubrication_cutoff_dx": cutoff, "reynolds": reynolds,
                                "stokes_impact": result.stokes_impact,
                                "approach_velocity": result.approach,
                                "closest_gap": result.closest_gap,
                                "problem": result.problem or ""},
                ))
            records.append(compare(
                CONVERGED_CASE, f"e_wet/e_dry spread over Δt (St={stokes:g}), {lubrication}",
                "bound", max(ratios) - min(ratios), 0.0, CONVERGED_SPREAD,
                "Δt independence (issue 14, gate 4)", resolution=cells,
                parameters={"dt": list(form["dt"]), "e_wet_over_e_dry": ratios},
            ))
    return records
