"""Validation of the converged IBM forcing (``[ibm] forcing = "converged"``; docs/ibm.md).

Two criteria, each with its tolerance written before the runs and not changed after:

1. ``ibm_converged_time_step``: Δt independence. K of Zick & Homsy's array at φ = 0.125,
   d/Δx = 10 may vary by less than 0.5 % (max/min − 1) over Δt ν/Δx² = 0.5, 0.25, 0.125.
2. ``ibm_converged_periodic_array``: one retraction c_r (``CONVERGED_RETRACTION``, calibrated
   once at φ = 0.125, d/Δx = 10 and frozen), K reported with it and without it: within 5 % of
   Zick & Homsy for φ <= 0.216 and 8 % for φ = 0.343 at d/Δx = 10; within 3 % for φ <= 0.216 at
   d/Δx = 20.

3. ``ibm_converged_moving``: the cases of ``ibm_bedload_scheme`` whose grains move or turn,
   with the converged forcing against the same references and tolerances (the paper-scheme
   cases' at d/Δx = 10, not re-derived): the rotating sphere, the torque-free sphere in shear
   (r = 1), ten Cate E1–E4 and the bouncing sphere at St = 27 and 152 with eq. (D1).

Each case runs two forms of the converged forcing: ``CONVERGED_SCHEME`` (the full increment,
the ``forced_cells`` mass source) and ``CAPPED_SCHEME`` (the capped increment, the
``enclosed_fluid`` mass source, the form stable in the dense bed), whose quantities carry the
suffix ``_capped``. Quantities without the retraction carry the suffix ``_no_retraction``;
those of ``ibm_converged_moving`` the suffix ``_converged``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from bedload.coupling import CAPPED_SCHEME, CONVERGED_RETRACTION, CONVERGED_SCHEME, CouplingParameters
from bedload.scenes.periodic_array import drag_coefficient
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
    tolerance_note=f"max/min − 1 of K over the time steps < {TIME_STEP_SPREAD:.1%}",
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
        records.append(compare(
            TIME_STEP_CASE, f"K(phi=0.125) spread over dt{name}", "bound", spread, 0.0,
            TIME_STEP_SPREAD, "Δt independence of the steady state",
            resolution=round(results[0].cells_per_d, 3), wall_s=sum(r.wall_s for r in results),
            parameters={"viscous_numbers": list(numbers), "K": values,
                        "retraction": CONVERGED_RETRACTION,
                        "steady": [r.converged for r in results]}))
    return records


@validation_case(
    ARRAY_CASE,
    title="Converged forcing: Stokes drag of a simple-cubic array (Zick & Homsy)",
    reference_source=ZICK_HOMSY,
    tolerance_note="5 % (φ <= 0.216) and 8 % (φ = 0.343) at d/Δx = 10, 3 % (φ <= 0.216) at "
    "d/Δx = 20",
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
            records.append(compare(
                ARRAY_CASE, f"K(phi={phi:g}){suffix}", "relative", result.K, table[phi], tol,
                ZICK_HOMSY, resolution=round(result.cells_per_d, 3), wall_s=result.wall_s,
                parameters={"solid_fraction": phi, "d_over_dx": result.cells_per_d,
                            "retraction": retraction, "steps": result.steps,
                            "converged": result.converged}))
    return records


@validation_case(
    MOVING_CASE,
    title="Converged forcing: rotating, shear-free-rotating, settling and bouncing spheres at d/Δx = 10",
    reference_source=f"Stokes: T = 8π η a³ ω; {SHEAR_SOURCE}; {TEN_CATE}; {BOUNCE_SOURCE}",
    tolerance_note="the tolerances of the paper-scheme cases (ibm_*) at d/Δx = 10, unchanged",
    topic="ibm",
    quick={"rotating": True, "shear": False, "ten Cate": [], "bounce St": []},
    full={"rotating": True, "shear": True, "ten Cate": ["E1", "E2", "E3", "E4"],
          "bounce St": [27, 152]},
)
def moving(form: Mapping[str, Any]) -> list[Record]:
    records = []
    for name, form_scheme in FORMS.items():
        scheme, suffix = converged(scheme=form_scheme), f"_converged{name}"
        if form["rotating"]:
            records += rotating_records(scheme, MOVING_CASE, suffix)
        if form["shear"]:
            records += shear_records(scheme, MOVING_CASE, suffix)
        records += (settling_records(form["ten Cate"], scheme, MOVING_CASE, suffix)
                    + bouncing_records(form["bounce St"], scheme, MOVING_CASE, suffix))
    return records
