"""The IBM validation cases at d/Δx = 10 with the bedload scene's scheme (docs/coupling.md).

The bedload scene runs the forcing subloop ended by a projection with three subloops
(``BEDLOAD_SCHEME``; docs/coupling.md "Stability": the paper's subloop is unstable in a dense
bed). The cases of ``ibm.py`` validate the paper's scheme; this one repeats their d/Δx = 10
forms with the bedload scheme against the same references and the same tolerances (fixed
there from the paper scheme's convergence, not re-derived): Zick & Homsy at φ = 0.064, 0.125,
0.216 and 0.343, the rotating sphere, the torque-free sphere in shear, ten Cate E1 (r = 1.16,
the stability-critical case) and E4 (the highest Re), and the bouncing sphere at St = 27 and 152
with the paper's lubrication (D1). Quantities carry the suffix ``_bedload_scheme``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from bedload.coupling import BEDLOAD_SCHEME, CouplingParameters
from bedload.scenes.periodic_array import drag_coefficient
from bedload.scenes.rotating_sphere import rotating_torque
from bedload.scenes.shear_sphere import shear_response
from bedload.validation import Record, compare, validation_case
from bedload.validation.cases.ibm import (
    ARRAY_TOLERANCE,
    BOUNCE_CASES,
    BOUNCE_DT_MAX,
    BOUNCE_SOURCE,
    BOUNCE_TOLERANCE,
    ROTATION_TOLERANCE,
    SETTLING_BOUNDS,
    SHEAR_TOLERANCE,
    TEN_CATE,
    ZICK_HOMSY,
    bounce_run,
    settling_run,
    zick_homsy_table,
)

CASE = "ibm_bedload_scheme"
SUFFIX = "_bedload_scheme"
CELLS = 10
SHEAR_SOURCE = "Stokes flow: ω = Γ̇/2 (Jeffery 1922), S = (20/3)π η a³ E (Batchelor & Green 1972)"


@validation_case(
    CASE,
    title="IBM validation at d/Δx = 10 with the bedload scene's scheme (subloop projection, 3 subloops)",
    reference_source=f"{ZICK_HOMSY}; Stokes flow; {TEN_CATE}; {BOUNCE_SOURCE}",
    tolerance_note="the tolerances of the paper-scheme cases (ibm_*) at d/Δx = 10, unchanged",
    topic="ibm",
    quick={"solid_fractions": [0.064], "rotating": False, "shear": False, "ten Cate": [],
           "bounce St": []},
    full={"solid_fractions": [0.064, 0.125, 0.216, 0.343], "rotating": True, "shear": True,
          "ten Cate": ["E1", "E4"], "bounce St": [27, 152]},
)
def bedload_scheme(form: Mapping[str, Any]) -> list[Record]:
    records = _arrays(form["solid_fractions"])
    if form["rotating"]:
        records += rotating_records()
    if form["shear"]:
        records += shear_records()
    return records + settling_records(form["ten Cate"]) + bouncing_records(form["bounce St"])


def _arrays(fractions: list[float]) -> list[Record]:
    table = zick_homsy_table()
    records = []
    for phi in fractions:
        result = drag_coefficient(phi, CELLS, BEDLOAD_SCHEME)
        tol = ARRAY_TOLERANCE[CELLS]["dilute" if phi <= 0.216 else "dense"]
        records.append(compare(
            CASE, f"K(phi={phi:g}){SUFFIX}", "relative", result.K, table[phi], tol, ZICK_HOMSY,
            resolution=round(result.cells_per_d, 3), wall_s=result.wall_s,
            parameters={"solid_fraction": phi, "steps": result.steps, "converged": result.converged}))
    return records


def rotating_records(params: CouplingParameters = BEDLOAD_SCHEME, case_name: str = CASE,
                     suffix: str = SUFFIX) -> list[Record]:
    ratio, result = rotating_torque(4.0, CELLS, params)
    return [compare(case_name, f"torque/(8 pi eta a^3 omega){suffix}", "relative", ratio, 1.0,
                    ROTATION_TOLERANCE[CELLS], "Stokes: T = 8π η a³ ω", resolution=CELLS,
                    wall_s=result.wall_s, parameters={"box_d": 4.0, "steps": result.steps,
                                                      "converged": result.converged})]


def shear_records(params: CouplingParameters = BEDLOAD_SCHEME, case_name: str = CASE,
                  suffix: str = SUFFIX) -> list[Record]:
    omega, stresslet, result = shear_response((4.0, 5.0, 4.0), CELLS, params)
    tol = SHEAR_TOLERANCE[CELLS]
    common = dict(resolution=CELLS, wall_s=result.wall_s,
                  parameters={"box_d": [4.0, 5.0, 4.0], "steps": result.steps,
                              "converged": result.converged})
    return [compare(case_name, f"omega/(shear/2){suffix}", "relative", omega, 1.0, tol["omega"],
                    SHEAR_SOURCE, **common),
            compare(case_name, f"S_xy/((20/3) pi eta a^3 E){suffix}", "relative", stresslet, 1.0,
                    tol["stresslet"], SHEAR_SOURCE, **common)]


def settling_records(cases: list[str], params: CouplingParameters = BEDLOAD_SCHEME, case_name: str = CASE,
              suffix: str = SUFFIX, cells: int = CELLS, t_end: float = 6.0) -> list[Record]:
    records = []
    for case in cases:
        s, run = settling_run(case, cells, params, t_end)
        common = dict(resolution=cells, wall_s=run.wall_s,
                      parameters={"case": case, "density_ratio": s.density_ratio,
                                  "reynolds": s.reynolds, "problem": run.problem or ""})
        records.append(compare(case_name, f"u_max/u_inf ({case}){suffix}", "range",
                               run.max_velocity, list(SETTLING_BOUNDS), None, TEN_CATE, **common))
        records.append(compare(case_name, f"stable to t_end ({case}){suffix}", "range",
                               1.0 if run.problem is None else 0.0, [1.0, 1.0], None, TEN_CATE,
                               **common))
    return records


def bouncing_records(stokes_numbers: list[float], params: CouplingParameters = BEDLOAD_SCHEME,
              case_name: str = CASE, suffix: str = SUFFIX) -> list[Record]:
    records = []
    for stokes, reynolds in BOUNCE_CASES.items():
        if stokes not in stokes_numbers:
            continue
        result = bounce_run(stokes, reynolds, CELLS, replace(params, lubrication=True))
        records.append(compare(
            case_name, f"e_wet/e_dry (St={stokes:g}){suffix}", "absolute", result.e_wet / 0.97,
            math.exp(-35.0 / result.stokes_impact), BOUNCE_TOLERANCE, BOUNCE_SOURCE,
            resolution=CELLS, wall_s=result.wall_s,
            parameters={"stokes_nominal": stokes, "stokes_impact": result.stokes_impact,
                        "dt_max": BOUNCE_DT_MAX, "problem": result.problem or ""}))
    return records


MARKERS_CASE = "ibm_markers_once_per_step"
MARKERS_SCHEME = replace(BEDLOAD_SCHEME, markers_every_substep=False)
MARKERS_SUFFIX = "_markers_once_per_step"


@validation_case(
    MARKERS_CASE,
    title="The bedload scheme with the markers rebuilt once per fluid step (moving grains)",
    reference_source=f"{TEN_CATE}; {BOUNCE_SOURCE}",
    tolerance_note="the tolerances of the paper-scheme cases (ibm_settling_sphere, "
    "ibm_bouncing_sphere) and of ibm_bedload_scheme, unchanged: the markers lag a grain by its "
    "displacement over one step, which only moving grains see (fixed arrays and prescribed "
    "rotation keep their markers either way)",
    topic="ibm",
    quick={"ten Cate": ["E1"], "cells_per_d": 5, "t_end": 4.0, "bounce St": []},
    full={"ten Cate": ["E1", "E4"], "cells_per_d": CELLS, "t_end": 6.0, "bounce St": [27, 152]},
)
def markers_once_per_step(form: Mapping[str, Any]) -> list[Record]:
    """The bounces run at d/Δx = 10 (``CELLS``), the full form's resolution."""
    return (settling_records(form["ten Cate"], MARKERS_SCHEME, MARKERS_CASE, MARKERS_SUFFIX,
                      cells=form["cells_per_d"], t_end=form["t_end"])
            + bouncing_records(form["bounce St"], MARKERS_SCHEME, MARKERS_CASE, MARKERS_SUFFIX))
