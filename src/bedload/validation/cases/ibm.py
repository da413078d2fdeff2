"""Validation of the immersed-boundary coupling against published data (docs/ibm.md).

Tolerances are fixed from the method's own measured convergence, before any comparison with
the reference, and never widened (docs/ibm.md, "Tolerances"): at each resolution the tolerance
is 1.25 × the discretisation error estimated by first-order Richardson extrapolation of the
code's own results at d/Δx = 5, 10, 20 (plus, where stated, the known size of the confinement
correction the reference does not include). Each case is also reported with the optional
hydrodynamic-radius correction (``CALIBRATED_RADIUS_SHIFT``, calibrated once on Zick & Homsy
φ = 0.064 and frozen), under the same tolerance, as quantities named ``..._radius_corrected``.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from typing import Any

from bedload.coupling import (
    BEDLOAD_SCHEME,
    CALIBRATED_RADIUS_SHIFT,
    CONVERGED_SCHEME,
    CouplingParameters,
)
from bedload.data import REFERENCE_DIR
from bedload.dem.contacts import ContactLaw
from bedload.scenes.bouncing_sphere import bounce
from bedload.scenes.periodic_array import drag_coefficient
from bedload.scenes.rotating_sphere import rotating_torque
from bedload.scenes.settling_sphere import settle, settling_model, setup
from bedload.scenes.shear_sphere import (
    flow_stresslet_ratio,
    omega_ratio,
    shear_response,
    steady_shear_model,
    stresslet_ratio,
)
from bedload.validation import Record, compare, records_dir, validation_case

ZICK_HOMSY = "Zick & Homsy (1982), J. Fluid Mech. 115, 13-26, Table 2"

# Relative tolerances by resolution (d/Δx) and solid-fraction class, from the self-convergence
# of K at φ = 0.064 (dilute) and φ = 0.343 (dense): K = 2.501, 2.648, 2.726 and 12.00, 13.10,
# 14.23 at d/Δx = 5, 10, 20 (docs/ibm.md gives the commands).
ARRAY_TOLERANCE = {5: {"dilute": 0.135, "dense": 0.27}, 10: {"dilute": 0.07, "dense": 0.18},
                   20: {"dilute": 0.035, "dense": 0.09}}
# Rotating sphere: torque/(8πηa³ω) = 0.883, 0.936 at d/Δx = 5, 10 (L = 4d), + 1 % for the
# periodic images (φ = 0.8 %).
ROTATION_TOLERANCE = {5: 0.15, 10: 0.08, 20: 0.04}
# Shear sphere: ω/(Γ̇/2) = 0.971, 0.996 and S_xy/((10/3)πηa³Γ̇) = 1.009, 1.008 at d/Δx = 5, 10,
# + 2 % for the walls at H = 5d and the periodic images.
SHEAR_TOLERANCE = {5: {"omega": 0.08, "stresslet": 0.025}, 10: {"omega": 0.05, "stresslet": 0.025}}


def zick_homsy_table() -> dict[float, float]:
    """K(φ) of the simple-cubic array from the shared reference table."""
    path = REFERENCE_DIR / "zick_homsy_1982_simple_cubic.csv"
    rows = [line for line in path.read_text().splitlines() if line and not line.startswith("#")]
    return {float(r["phi"]): float(r["K"]) for r in csv.DictReader(rows)}


def _variants(cells: int, corrected_at: list[int]) -> list[tuple[str, CouplingParameters]]:
    """The paper's scheme at d/Δx = ``cells`` and, where ``cells`` is in ``corrected_at``, the
    radius-corrected one."""
    corrected = [("_radius_corrected", CouplingParameters(radius_shift=CALIBRATED_RADIUS_SHIFT))]
    return [("", CouplingParameters())] + (corrected if cells in corrected_at else [])


@validation_case(
    "ibm_periodic_array",
    title="Stokes drag of a simple-cubic array of fixed spheres",
    reference_source=ZICK_HOMSY,
    tolerance_note="1.25 × the Richardson-estimated discretisation error of K at each d/Δx "
    "(dilute φ <= 0.216 from φ = 0.064, dense from φ = 0.343)",
    config="configs/validation/ibm_periodic_array.toml",
    topic="ibm",
    quick={"solid_fractions": [0.064, 0.343], "cells_per_d": [5], "smallest_phi_at": {},
           "radius_corrected_at": []},
    full={"solid_fractions": "all", "cells_per_d": [5, 10, 20], "smallest_phi_at": {20: 0.125},
          "radius_corrected_at": [10]},
)
def periodic_array(form: Mapping[str, Any]) -> list[Record]:
    """``solid_fractions``: those of the table to run ("all": every one); ``smallest_phi_at``:
    per d/Δx, the smallest φ run there (d/Δx = 20 costs eight times d/Δx = 10)."""
    table = zick_homsy_table()
    wanted = form["solid_fractions"]
    records = []
    for phi, reference in sorted(table.items()):
        if wanted != "all" and phi not in wanted:
            continue
        for cells in form["cells_per_d"]:
            if phi < form["smallest_phi_at"].get(cells, 0.0):
                continue
            for suffix, params in _variants(cells, form["radius_corrected_at"]):
                result = drag_coefficient(phi, cells, params)
                tol = ARRAY_TOLERANCE[cells]["dilute" if phi <= 0.216 else "dense"]
                records.append(compare(
                    "ibm_periodic_array", f"K(phi={phi:g}){suffix}", "relative", result.K, reference,
                    tol, ZICK_HOMSY, resolution=round(result.cells_per_d, 3), wall_s=result.wall_s,
                    parameters={"solid_fraction": phi, "d_over_dx": result.cells_per_d,
                                "radius_shift": params.radius_shift, "steps": result.steps,
                                "converged": result.converged},
                ))
    return records


@validation_case(
    "ibm_rotating_sphere",
    title="Torque on a sphere rotating in quiescent fluid (Re = 0.25)",
    reference_source="Stokes flow: T = 8π η a³ ω (e.g. Happel & Brenner 1965, §5-3)",
    tolerance_note="1.25 × the Richardson-estimated error at each d/Δx + 1 % periodic images (L = 4d)",
    config="configs/validation/ibm_rotating_sphere.toml",
    topic="ibm",
    quick={"cells_per_d": [5], "radius_corrected_at": []},
    full={"cells_per_d": [5, 10], "radius_corrected_at": [5, 10]},
)
def rotating_sphere(form: Mapping[str, Any]) -> list[Record]:
    records = []
    for cells in form["cells_per_d"]:
        for suffix, params in _variants(cells, form["radius_corrected_at"]):
            ratio, result = rotating_torque(4.0, cells, params)
            records.append(compare(
                "ibm_rotating_sphere", f"torque/(8 pi eta a^3 omega){suffix}", "relative", ratio, 1.0,
                ROTATION_TOLERANCE[cells], "Stokes: T = 8π η a³ ω", resolution=cells,
                wall_s=result.wall_s,
                parameters={"box_d": 4.0, "radius_shift": params.radius_shift, "steps": result.steps,
                            "converged": result.converged},
            ))
    return records


@validation_case(
    "ibm_shear_sphere",
    title="Torque-free sphere in simple shear: rotation rate and stresslet (Re = 0.25)",
    reference_source="Stokes flow: ω = Γ̇/2, S = (20/3)π η a³ E (Batchelor & Green 1972)",
    tolerance_note="1.25 × the Richardson-estimated error at each d/Δx + 2 % walls (H = 5d) and images",
    config="configs/validation/ibm_shear_sphere.toml",
    topic="ibm",
    quick={"cells_per_d": [5], "radius_corrected_at": []},
    full={"cells_per_d": [5, 10], "radius_corrected_at": [5, 10]},
)
def shear_sphere(form: Mapping[str, Any]) -> list[Record]:
    source = "Stokes flow: ω = Γ̇/2 (Jeffery 1922), S = (20/3)π η a³ E (Batchelor & Green 1972)"
    records = []
    for cells in form["cells_per_d"]:
        for suffix, params in _variants(cells, form["radius_corrected_at"]):
            omega, stresslet, result = shear_response((4.0, 5.0, 4.0), cells, params)
            tol = SHEAR_TOLERANCE[cells]
            common = dict(resolution=cells, wall_s=result.wall_s,
                          parameters={"box_d": [4.0, 5.0, 4.0], "radius_shift": params.radius_shift,
                                      "steps": result.steps, "converged": result.converged})
            records.append(compare("ibm_shear_sphere", f"omega/(shear/2){suffix}", "relative", omega,
                                   1.0, tol["omega"], source, **common))
            records.append(compare("ibm_shear_sphere", f"S_xy/((20/3) pi eta a^3 E){suffix}",
                                   "relative", stresslet, 1.0, tol["stresslet"], source, **common))
    return records


FLOW_STRESSLET_TOLERANCE = 0.02
"""The reported stresslet against the flow's: equal within 2 % (issue 14, gate 5), fixed before
the runs."""
FLOW_STRESSLET_CELLS = (3.0, 5.0)
"""The surfaces of the flow's stresslet, r = a + this many Δx: outside the forcing shell (the α
transition and the interpolation stencil reach about 2Δx beyond a); the first is the one
compared, the second says how surface-independent the reading is."""
FLOW_STRESSLET_STEADY = 1e-6
"""Relative change per check below which the shear sphere counts as steady: the flow outside
the shell settles more slowly than ω and the reported S (at 1e-4 its surface integral still
drifts by percents)."""
FLOW_STRESSLET_SCHEMES = {"paper": CouplingParameters(), "bedload": BEDLOAD_SCHEME,
                          "converged": CONVERGED_SCHEME}


@validation_case(
    "ibm_flow_stresslet",
    title="Torque-free sphere in simple shear: the reported stresslet against the one the flow "
    "carries (a surface integral outside the forcing shell)",
    reference_source="the flow's own stresslet, ∫ [½(r σ·n + σ·n r) − η(u n + n u)] dS over a "
    "sphere around the grain (Batchelor 1970); and Stokes flow's S = (20/3)π η a³ E",
    tolerance_note="reported/flow within 2 % (issue 14); flow/theory within the shear sphere's "
    "stresslet tolerance",
    topic="ibm",
    quick={"cells_per_d": [5], "schemes": ["paper"]},
    full={"cells_per_d": [5, 10], "schemes": list(FLOW_STRESSLET_SCHEMES)},
)
def flow_stresslet(form: Mapping[str, Any]) -> list[Record]:
    """Per scheme and d/Δx: the shear sphere at steady state (``FLOW_STRESSLET_STEADY``), its
    reported S_xy over the flow's S_xy through r = a + 3Δx, and the flow's over theory; and
    the reported S_xy with the inner stress reduced to its pressure (``stresslet_inner =
    "pressure"``) over the flow's, against the same 2 %."""
    source = "Batchelor (1970), J. Fluid Mech. 41, 545, eq. (2.13); Batchelor & Green (1972)"
    records = []
    for cells in form["cells_per_d"]:
        for scheme in form["schemes"]:
            model, result = steady_shear_model((4.0, 5.0, 4.0), cells,
                                               FLOW_STRESSLET_SCHEMES[scheme],
                                               tolerance=FLOW_STRESSLET_STEADY, max_steps=20000)
            reported = stresslet_ratio(model)
            pressure_only = stresslet_ratio(model, inner="pressure")
            flow = [flow_stresslet_ratio(model, k) for k in FLOW_STRESSLET_CELLS]
            common = dict(resolution=cells, wall_s=result.wall_s, parameters={
                "scheme": scheme, "box_d": [4.0, 5.0, 4.0], "steps": result.steps,
                "converged": result.converged, "reported/theory": reported,
                "reported (inner pressure only)/theory": pressure_only,
                "omega/(shear/2)": omega_ratio(model),
                **{f"flow/theory at r = a + {k:g} dx": v
                   for k, v in zip(FLOW_STRESSLET_CELLS, flow, strict=True)}})
            records.append(compare("ibm_flow_stresslet", f"S_xy reported / S_xy of the flow, {scheme}",
                                   "relative", reported / flow[0], 1.0, FLOW_STRESSLET_TOLERANCE,
                                   source, **common))
            records.append(compare("ibm_flow_stresslet",
                                   f"S_xy of the flow/((20/3) pi eta a^3 E), {scheme}", "relative",
                                   flow[0], 1.0, SHEAR_TOLERANCE[cells]["stresslet"], source,
                                   **common))
            records.append(compare("ibm_flow_stresslet",
                                   f"S_xy reported with the inner pressure only / S_xy of the "
                                   f"flow, {scheme}", "relative", pressure_only / flow[0], 1.0,
                                   FLOW_STRESSLET_TOLERANCE, source, **common))
    return records


TEN_CATE = "ten Cate, Nieuwstad, Derksen & Van den Akker (2002), Phys. Fluids 14, 4012"
# The measured trajectories (their Fig. 5) are not available here; the bounds on u_max/u_inf use
# only the tabulated u_inf: the unbounded settling velocity is the upper bound (the container
# walls slow the sphere), the Stokes-regime wall correction of a sphere on the axis of a tube of
# d/D = 0.15 (Haberman & Sayre 1958: 1 − 2.105 λ + 2.087 λ³ − ... = 0.69) the lower one, since
# wall effects weaken as Re grows.
SETTLING_BOUNDS = (0.69, 1.0)


@validation_case(
    "ibm_settling_sphere",
    title="Sphere settling in a closed container (ten Cate et al. 2002, cases E1-E4)",
    reference_source=TEN_CATE + "; Haberman & Sayre (1958) wall correction for the lower bound",
    tolerance_note="u_max/u_inf within [0.69, 1.0] (bounds from u_inf and the Stokes wall "
    "correction; the measured trajectories are not available); the run must stay stable to t_end",
    config="configs/validation/ibm_settling_sphere.toml",
    topic="ibm",
    quick={"cases": ["E1"], "cells_per_d": [5], "t_end": 4.0, "write_histories": False},
    full={"cases": ["E1", "E2", "E3", "E4"], "cells_per_d": [5, 10], "t_end": 6.0,
          "write_histories": True},
)
def settling_sphere(form: Mapping[str, Any]) -> list[Record]:
    """``write_histories``: the velocity histories go to docs/validation/ (``_write_history``)."""
    records = []
    for case in form["cases"]:
        for cells in form["cells_per_d"]:
            s, run = settling_run(case, cells, CouplingParameters(), form["t_end"])
            common = dict(resolution=cells, wall_s=run.wall_s,
                          parameters={"case": case, "density_ratio": s.density_ratio,
                                      "reynolds": s.reynolds, "problem": run.problem or ""})
            records.append(compare("ibm_settling_sphere", f"u_max/u_inf ({case})", "range",
                                   run.max_velocity, list(SETTLING_BOUNDS), None, TEN_CATE, **common))
            records.append(compare("ibm_settling_sphere", f"stable to t_end ({case})", "range",
                                   1.0 if run.problem is None else 0.0, [1.0, 1.0], None, TEN_CATE,
                                   **common))
            if form["write_histories"]:
                _write_history(case, cells, run)
    return records


def settling_run(case: str, cells: int, params: CouplingParameters, t_end: float) -> tuple[Any, Any]:
    """(setup, run) of ten Cate case ``case`` at d/Δx = ``cells``: dry restitution 0.97,
    t_col = 0.05, 50 DEM steps per contact, run to ``t_end``."""
    s = setup({"case": case})
    return s, settle(settling_model(s, cells, params, ContactLaw(0.97, 0.05), 50.0), t_end)


def _write_history(case: str, cells: int, run) -> None:
    """docs/validation/settling_sphere_<case>_d<cells>.csv: t u_inf/d, u/u_inf, height/d."""
    path = records_dir().parent / f"settling_sphere_{case}_d{cells}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = ["# bedload ibm_settling_sphere: settling velocity history (units d, u_inf)", "t,u,height"]
    lines += [f"{t:.6g},{u:.6g},{y:.6g}" for t, u, y in zip(run.t, run.velocity, run.height, strict=False)]
    path.write_text("\n".join(lines) + "\n")


BOUNCE_SOURCE = ("Gondret, Lance & Petit (2002), Phys. Fluids 14, 643 and Joseph, Zenit, Hunt & "
                 "Rosenwinkel (2001), J. Fluid Mech. 433, 329, as summarised by the fit "
                 "e_wet/e_dry = exp(-35/St) attributed to Legendre, Daniel & Guiraud (2005), Phys. "
                 "Fluids 17, 097105 (the data points themselves could not be obtained here)")
# The experimental e_wet/e_dry points are not tabulated in bedload/data/reference/; the comparison
# uses the published fit through them, within ±0.1 in e_wet/e_dry (an estimate of the
# experiments' scatter about it, not a measured one).
BOUNCE_TOLERANCE = 0.1
BOUNCE_CASES = {27.0: 30.0, 152.0: 164.0}  # St: Re (bedload/data/reference/gondret_2002_cases.csv)
# Lubrication forms (bedload.dem.lubrication): the paper's eq. (D1) for gaps <= R/2, and the
# resolved-gap correction below δ_c = 1 Δx (the gap down to which the grid carries the film).
BOUNCE_LUBRICATION = {"D1": ("", 0.0), "resolved-gap": (" resolved-gap lubrication", 1.0)}
"""Form: (quantity suffix, cut-off δ_c in Δx; 0 = eq. D1 to R/2)."""
BOUNCE_DT_MAX = 0.02  # d/u_in: the fluid step of every run (CFL 0.5 allows more at d/Δx <= 10)
BOUNCE_T_COL = 0.02  # d/u_in: the contact duration (one fluid step)


@validation_case(
    "ibm_bouncing_sphere",
    title="Immersed sphere bouncing on a wall, lubrication on: e_wet/e_dry against St",
    reference_source=BOUNCE_SOURCE,
    tolerance_note="absolute 0.1 in e_wet/e_dry: the estimated scatter of the experiments about "
    "the fit (not widened); e_wet is not converged in Δt (docs/ibm.md), so a pass is not yet "
    "evidence of accuracy",
    config="configs/validation/ibm_bouncing_sphere.toml",
    topic="ibm",
    quick={"stokes": [27], "cells_per_d": [5], "lubrication": ["D1"]},
    full={"stokes": [27, 152], "cells_per_d": [5, 8, 10], "lubrication": ["D1", "resolved-gap"]},
)
def bouncing_sphere(form: Mapping[str, Any]) -> list[Record]:
    records = []
    for stokes, reynolds in BOUNCE_CASES.items():
        if stokes not in form["stokes"]:
            continue
        for cells in form["cells_per_d"]:
            for lubrication in form["lubrication"]:
                suffix, cutoff = BOUNCE_LUBRICATION[lubrication]
                result = bounce_run(stokes, reynolds, cells, CouplingParameters(lubrication=True),
                                    cutoff)
                records.append(compare(
                    "ibm_bouncing_sphere", f"e_wet/e_dry (St={stokes:g}){suffix}", "absolute",
                    result.e_wet / 0.97, math.exp(-35.0 / result.stokes_impact), BOUNCE_TOLERANCE,
                    BOUNCE_SOURCE, resolution=cells, wall_s=result.wall_s,
                    parameters={"stokes_nominal": stokes, "stokes_impact": result.stokes_impact,
                                "approach_velocity": result.approach, "reynolds": reynolds,
                                "lubrication_cutoff_dx": cutoff, "dt_max": BOUNCE_DT_MAX,
                                "problem": result.problem or ""},
                ))
    return records


def bounce_run(stokes: float, reynolds: float, cells: int, params: CouplingParameters,
               cutoff: float = 0.0, dt: float = BOUNCE_DT_MAX, t_col: float = BOUNCE_T_COL) -> Any:
    """One bounce of the case (3.5 d/u_in, fluid step ``dt``, contact duration ``t_col``, both
    in d/u_in) with ``params`` (lubrication on) and the lubrication cut-off ``cutoff`` (Δx;
    0 = eq. D1)."""
    return bounce(stokes, reynolds, cells_per_d=cells, t_end=3.5, dt_max=dt, t_col=t_col,
                  params=params, lubrication_cutoff=cutoff)
