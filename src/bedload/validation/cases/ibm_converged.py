"""Validation of the converged IBM forcing (``[ibm] forcing = "converged"``; docs/ibm.md).

Two criteria, each with its tolerance written before the runs and not changed after:

1. ``ibm_converged_time_step``: Δt independence. K of Zick & Homsy's array at φ = 0.125,
   d/Δx = 10 may vary by less than 0.5 % (max/min − 1) over Δt ν/Δx² = 0.5, 0.25, 0.125.
   In this case and the next every run must also have met its steady test within its time
   limit (a record ``steady ...`` per run or set of runs).
2. ``ibm_converged_periodic_array``: one retraction c_r (``CONVERGED_RETRACTION``, calibrated
   once at φ = 0.125, d/Δx = 10 and frozen), K reported with it and without it: within 5 % of
   Zick & Homsy for φ <= 0.216 and 8 % for φ = 0.343 at d/Δx = 10; within 3 % for φ <= 0.216 at
   d/Δx = 20.

   ``ibm_converged_array_resolution``: where the dense array's 8 % fails. K at φ = 0.343 over
   d/Δx from 9 to 20 with the frozen c_r, each against the same 8 %, with the gap between
   neighbouring spheres in cells recorded (the box is a whole number of cells, so d/Δx is
   near, not at, the nominal value).

3. ``ibm_wall_approach``: a sphere driven towards a wall in Stokes flow
   (``scenes.wall_approach``) at three Δt: at every gap from 0.4 d down to 0.02 d the force
   may vary by less than 1 % over Δt, and at gaps of at least 2 Δx F/λ, divided by the box
   factor, must be within 5 % of 1 (Brenner 1961); the gap down to which the grid resolves
   the film (``resolved_down_to``) is recorded. Run with the six-faces mass source and with
   the enclosed fluid (suffix ``_enclosed``).
4. ``ibm_converged_moving``: the cases of ``ibm_bedload_scheme`` whose grains move or turn,
   with the converged forcing against the same references and tolerances (the paper-scheme
   cases' at d/Δx = 10, not re-derived): the rotating sphere, the torque-free sphere in shear
   (r = 1), ten Cate E1–E4 and the bouncing sphere at St = 27 and 152 with eq. (D1).

Cases 1, 2 and 4 run two forms of the converged forcing: ``CONVERGED_SCHEME`` (the full
increment, the ``forced_cells`` mass source) and ``CAPPED_SCHEME`` (the capped increment, the
``enclosed_fluid`` mass source, the form stable in the dense bed), whose quantities carry the
suffix ``_capped``; case 3 runs the full increment with each mass source (``ENCLOSED_SCHEME``,
suffix ``_enclosed``). Quantities without the retraction carry the suffix ``_no_retraction``;
those of ``ibm_converged_moving`` the suffix ``_converged``.

5. ``ibm_hydro_moving``: case 4's free spheres with ``HYDRO_SCHEME`` (the full increment, the
   enclosed fluid and the hydrodynamic virtual mass; suffix ``_converged_hydro``) and
   ``CAPPED_HYDRO_SCHEME`` (the capped increment instead; ``_converged_capped_hydro``). Its fixed
   and prescribed grains hold their own loads, so the records of cases 1–3 stand for it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from bedload.coupling import (
    CAPPED_HYDRO_SCHEME,
    CAPPED_SCHEME,
    CONVERGED_RETRACTION,
    CONVERGED_SCHEME,
    ENCLOSED_SCHEME,
    HYDRO_SCHEME,
    CouplingParameters,
)
from bedload.scenes.periodic_array import drag_coefficient
from bedload.scenes.wall_approach import WallApproach, approach_forces, box_factor
from bedload.validation import Record, compare, validation_case
from bedload.validation.cases.ibm import BOUNCE_SOURCE, TEN_CATE, ZICK_HOMSY, zick_homsy_table
from bedload.validation.cases.ibm_scheme import (
    SHEAR_SOURCE,
    bouncing_records,
    rotating_records,
    settling_records,
    shear_records,
)

TIME_STEP_CASE = "ibm_converged_time_step"
ARRAY_CASE = "ibm_converged_periodic_array"
RESOLUTION_CASE = "ibm_converged_array_resolution"
MOVING_CASE = "ibm_converged_moving"
TIME_STEP_SPREAD = 0.005
ARRAY_TOLERANCE = {10: {"dilute": 0.05, "dense": 0.08}, 20: {"dilute": 0.03}}
STEADY = 1e-6
"""Steady-state tolerance of ``drag_coefficient`` (relative change of U per check)."""


FORMS = {"": CONVERGED_SCHEME, "_capped": CAPPED_SCHEME}
"""The forms of the converged forcing each case runs, by the suffix of their quantities."""


def converged(retraction: float = CONVERGED_RETRACTION,
              scheme: CouplingParameters = CONVERGED_SCHEME) -> CouplingParameters:
    """The converged forcing ``scheme`` with the α profile retracted by ``retraction`` cells."""
    return replace(scheme, radius_shift=-retraction)


@validation_case(
    TIME_STEP_CASE,
    title="Converged forcing: the steady drag of a periodic array does not depend on Δt",
    reference_source="Δt independence of the steady state (at a steady state the forcing's increment "
    "vanishes, so nothing in it depends on Δt); K itself: " + ZICK_HOMSY,
    tolerance_note=f"max/min − 1 of K over the time steps < {TIME_STEP_SPREAD:.1%}, every run "
    "steady within its time limit",
    topic="ibm",
    quick={"cells_per_d": 5, "viscous_numbers": [0.5, 0.25]},
    full={"cells_per_d": 10, "viscous_numbers": [0.5, 0.25, 0.125]},
)
def time_step_independence(form: Mapping[str, Any]) -> list[Record]:
    cells, numbers = form["cells_per_d"], form["viscous_numbers"]
    records = []
    for name, scheme in FORMS.items():
        results = [drag_coefficient(0.125, cells, converged(scheme=scheme), viscous_number=s,
                                    tolerance=STEADY) for s in numbers]
        values = [r.K for r in results]
        spread = max(values) / min(values) - 1.0
        common = dict(resolution=round(results[0].cells_per_d, 3),
                      wall_s=sum(r.wall_s for r in results),
                      parameters={"viscous_numbers": list(numbers), "K": values,
                                  "retraction": CONVERGED_RETRACTION,
                                  "steady": [r.converged for r in results]})
        records.append(compare(
            TIME_STEP_CASE, f"K(phi=0.125) spread over dt{name}", "bound", spread, 0.0,
            TIME_STEP_SPREAD, "Δt independence of the steady state", **common))
        records.append(steady_record(TIME_STEP_CASE, f"steady at every dt{name}",
                                     all(r.converged for r in results), **common))
    return records


def steady_record(case: str, quantity: str, steady: bool, **common: Any) -> Record:
    """1 when the run(s) met the steady test of ``drag_coefficient`` within its time limit: a K
    compared while still moving is not a steady drag."""
    return compare(case, quantity, "range", 1.0 if steady else 0.0, [1.0, 1.0], None,
                   f"steady to {STEADY:g} per check within the time limit", **common)


@validation_case(
    ARRAY_CASE,
    title="Converged forcing: Stokes drag of a simple-cubic array (Zick & Homsy)",
    reference_source=ZICK_HOMSY,
    tolerance_note="5 % (φ <= 0.216) and 8 % (φ = 0.343) at d/Δx = 10, 3 % (φ <= 0.216) at "
    "d/Δx = 20; every run steady within its time limit",
    topic="ibm",
    quick={"runs": [[0.125, 10]], "without retraction": False},
    full={"runs": [[phi, 10] for phi in (0.064, 0.125, 0.216, 0.343)]
          + [[phi, 20] for phi in (0.064, 0.125, 0.216)], "without retraction": True},
)
def periodic_array(form: Mapping[str, Any]) -> list[Record]:
    table = zick_homsy_table()
    variants = [(name, CONVERGED_RETRACTION, scheme) for name, scheme in FORMS.items()]
    if form["without retraction"]:
        variants += [(f"_no_retraction{name}", 0.0, scheme) for name, scheme in FORMS.items()]
    records = []
    for phi, cells in form["runs"]:
        for suffix, retraction, scheme in variants:
            result = drag_coefficient(phi, cells, converged(retraction, scheme), tolerance=STEADY)
            tol = ARRAY_TOLERANCE[cells]["dilute" if phi <= 0.216 else "dense"]
            common = dict(resolution=round(result.cells_per_d, 3), wall_s=result.wall_s,
                          parameters={"solid_fraction": phi, "d_over_dx": result.cells_per_d,
                                      "retraction": retraction, "steps": result.steps,
                                      "converged": result.converged})
            records.append(compare(ARRAY_CASE, f"K(phi={phi:g}){suffix}", "relative", result.K,
                                   table[phi], tol, ZICK_HOMSY, **common))
            records.append(steady_record(ARRAY_CASE, f"steady (phi={phi:g}){suffix}",
                                         result.converged, **common))
    return records


@validation_case(
    RESOLUTION_CASE,
    title="Converged forcing: the dense array's drag against resolution (φ = 0.343, the gap "
    "between spheres in cells)",
    reference_source=ZICK_HOMSY,
    tolerance_note="8 % at every d/Δx, the dense tolerance of ibm_converged_periodic_array "
    "(issue 14's at d/Δx = 10); every run steady within its time limit",
    topic="ibm",
    quick={"cells_per_d": [10, 13]},
    full={"cells_per_d": [9, 10, 11, 12, 13, 15, 20]},
)
def array_resolution(form: Mapping[str, Any]) -> list[Record]:
    """K at φ = 0.343 with ``CONVERGED_SCHEME`` and the frozen retraction at each nominal
    d/Δx; ``gap_cells`` = (L − d)/Δx, the fluid between neighbours along an axis."""
    phi = 0.343
    reference = zick_homsy_table()[phi]
    tol = ARRAY_TOLERANCE[10]["dense"]
    records = []
    for cells in form["cells_per_d"]:
        result = drag_coefficient(phi, cells, converged(), tolerance=STEADY)
        gap_cells = result.cells_per_side - result.cells_per_d
        common = dict(resolution=round(result.cells_per_d, 3), wall_s=result.wall_s,
                      parameters={"solid_fraction": phi, "d_over_dx": result.cells_per_d,
                                  "gap_cells": gap_cells, "retraction": CONVERGED_RETRACTION,
                                  "steps": result.steps})
        label = f"phi={phi:g}, d/dx={result.cells_per_d:.3g}, gap {gap_cells:.2f} dx"
        records.append(compare(RESOLUTION_CASE, f"K({label})", "relative", result.K, reference,
                               tol, ZICK_HOMSY, **common))
        records.append(steady_record(RESOLUTION_CASE, f"steady ({label})", result.converged,
                                     **common))
    return records


MOVING_REFERENCES = {
    "reference_source": f"Stokes: T = 8π η a³ ω; {SHEAR_SOURCE}; {TEN_CATE}; {BOUNCE_SOURCE}",
    "tolerance_note": "the tolerances of the paper-scheme cases (ibm_*) at d/Δx = 10, unchanged",
    "topic": "ibm",
}
"""What the moving-sphere cases compare against (``ibm_converged_moving``, ``ibm_hydro_moving``)."""
MOVING_FULL = {"shear": True, "ten Cate": ["E1", "E2", "E3", "E4"], "bounce St": [27, 152]}


@validation_case(
    MOVING_CASE,
    title="Converged forcing: rotating, shear-free-rotating, settling and bouncing spheres at d/Δx = 10",
    **MOVING_REFERENCES,
    quick={"rotating": True, "shear": False, "ten Cate": [], "bounce St": []},
    full={"rotating": True, **MOVING_FULL},
)
def moving(form: Mapping[str, Any]) -> list[Record]:
    return moving_records(MOVING_CASE, form, FORMS)


def moving_records(case: str, form: Mapping[str, Any],
                   forms: Mapping[str, CouplingParameters]) -> list[Record]:
    """The moving-sphere records of ``case`` for each of ``forms`` (suffix → scheme)."""
    records = []
    for name, form_scheme in forms.items():
        scheme, suffix = converged(scheme=form_scheme), f"_converged{name}"
        if form["rotating"]:
            records += rotating_records(scheme, case, suffix)
        if form["shear"]:
            records += shear_records(scheme, case, suffix)
        records += (settling_records(form["ten Cate"], scheme, case, suffix)
                    + bouncing_records(form["bounce St"], scheme, case, suffix))
    return records


HYDRO_MOVING_CASE = "ibm_hydro_moving"


@validation_case(
    HYDRO_MOVING_CASE,
    title="Converged forcing with the hydrodynamic virtual mass: the moving spheres of "
    "ibm_converged_moving at d/Δx = 10",
    **MOVING_REFERENCES,
    quick={"rotating": False, "shear": True, "ten Cate": [], "bounce St": []},
    full={"rotating": False, **MOVING_FULL},
)
def hydro_moving(form: Mapping[str, Any]) -> list[Record]:
    """``HYDRO_SCHEME`` and ``CAPPED_HYDRO_SCHEME`` in the cases of ``ibm_converged_moving``
    whose grains are free (the
    rotating sphere is prescribed, so its records would be the full increment's)."""
    return moving_records(HYDRO_MOVING_CASE, form,
                          {"_hydro": HYDRO_SCHEME, "_capped_hydro": CAPPED_HYDRO_SCHEME})


WALL_CASE = "ibm_wall_approach"
WALL_GAPS = (0.4, 0.3, 0.2, 0.15, 0.1, 0.07, 0.05, 0.03, 0.02)
"""Gaps (d) at which the approach is read, down to a fiftieth of d; the largest sets the box
factor."""
WALL_SPREAD = 0.01
WALL_BRENNER = 0.05
WALL_RESOLVED = 2.0
"""Gaps of at least ``WALL_RESOLVED`` Δx are compared with Brenner (normalised by the box
factor, ``wall_approach.box_factor``) within ``WALL_BRENNER``; every gap's force may vary by
at most ``WALL_SPREAD`` ((max − min)/min |F|) over the time steps."""
WALL_FORMS = {"": CONVERGED_SCHEME, "_enclosed": ENCLOSED_SCHEME}
"""The converged forcing with the six-faces mass source and with the enclosed fluid."""
WALL_SOURCE = "Brenner (1961), Chem. Eng. Sci. 16, 242, eq. (2.19)"


def resolved_down_to(result: WallApproach, cells_per_d: int) -> float:
    """The smallest gap (Δx) down to which every sampled gap's normalised force F/(λ box factor)
    is within ``WALL_BRENNER`` of 1: the gap the grid resolves, below which a lubrication
    correction has to act (δ_c of docs/ibm.md "Lubrication")."""
    factor = box_factor(result)
    smallest = result.gaps[0]
    for gap, force, brenner in zip(result.gaps, result.force, result.brenner, strict=True):
        if abs(force / (brenner * factor) - 1.0) > WALL_BRENNER:
            break
        smallest = gap
    return smallest * cells_per_d


@validation_case(
    WALL_CASE,
    title="Converged forcing: a sphere driven towards a wall, against Brenner, at three Δt",
    reference_source=f"{WALL_SOURCE}; Δt independence of the resolved force",
    tolerance_note=f"force spread over Δt < {WALL_SPREAD:.0%} at every gap; F/(λ × box factor) "
    f"within {WALL_BRENNER:.0%} of 1 at gaps >= {WALL_RESOLVED:g} Δx",
    topic="ibm",
    quick={"cells_per_d": 5, "time_steps": [0.02, 0.01]},
    full={"cells_per_d": 10, "time_steps": [0.01, 0.005, 0.0025]},
)
def wall_approach(form: Mapping[str, Any]) -> list[Record]:
    cells = form["cells_per_d"]
    records = []
    for name, scheme in WALL_FORMS.items():
        runs = [approach_forces(cells, dt, scheme, WALL_GAPS) for dt in form["time_steps"]]
        finest = runs[-1]
        wall = sum(r.wall_s for r in runs)
        common = {"cells_per_d": cells, "time_steps": list(form["time_steps"]),
                  "box_factor": box_factor(finest),
                  "resolved_down_to_dx": resolved_down_to(finest, cells)}
        for i, gap in enumerate(WALL_GAPS):
            forces = [r.force[i] for r in runs]
            # (max − min)/min |F|: max/min − 1 for forces of one sign, large when one flips
            smallest = min(abs(f) for f in forces)
            spread = (max(forces) - min(forces)) / smallest if smallest > 0 else math.inf
            records.append(compare(
                WALL_CASE, f"F spread over dt at gap {gap:g} d{name}", "bound",
                spread, 0.0, WALL_SPREAD,
                "Δt independence of the resolved force", resolution=cells, wall_s=wall,
                parameters={**common, "gap_d": gap, "force": forces,
                            "brenner": finest.brenner[i]}))
            if i > 0 and gap * cells >= WALL_RESOLVED:  # the largest gap sets the box factor
                records.append(compare(
                    WALL_CASE, f"F/(lambda box factor) at gap {gap:g} d{name}", "relative",
                    finest.force[i] / (finest.brenner[i] * box_factor(finest)), 1.0, WALL_BRENNER,
                    WALL_SOURCE, resolution=cells, wall_s=wall,
                    parameters={**common, "gap_d": gap, "force": finest.force[i],
                                "brenner": finest.brenner[i]}))
    return records
