"""Stability map of the IBM–DEM coupling (docs/coupling.md "Stability"): where the method breaks.

One sphere settling (or rising) in a laterally periodic column (4 × 8 × 4 d, d/Δx = 5,
Re = u_V d/ν = 10 with u_V = |r − 1| g d²/(18ν) = 1, ``settling_sphere`` custom), started 2.5 d
above the bottom wall so that it reaches it and bounces (dry e = 0.97) within t = 4 d/u_V.
Varied one at a time around the reference point (r = 2.5, CFL 0.5, Δt_DEM/t_col = 1/50,
Δ_α = 1.3 Δx): the density ratio, the CFL target, Δt_DEM/t_col and the IBM thickness.

A run is *stable* when it reaches t_end with a healthy state (finite fields, CFL below the RK3
limit, overlap below 10 % of d) and the sphere's kinetic energy never exceeds 1.5 × its largest
value before the first contact plus the potential energy released (no spurious energy gain).
Records: quantity ``stable``, value 1 (stable) or 0 (unstable), drawn green/red on
docs/stability.md. What a record checks is the code's guard: ``bedload.coupling.check_stability``
must refuse exactly the unstable configurations. The expected value is 1 for a configuration
the code accepts and 0 for one it refuses (kind ``range`` [expected, expected]), so a record
fails when the code would let a user run an unstable configuration, or refuses a stable one.
The quick form runs only configurations the code accepts; the full form maps the refused ones
too (with the check bypassed), recorded with ``parameters["refused"] = True``.

``stability_scheme_map`` runs the same column over density ratio × CFL target (the Δt the run
takes scales with it) once per coupling scheme: the paper's, the bedload scene's, and the
converged forcing with each increment and with the hydrodynamic virtual mass (``SCHEME_MAP``). A configuration the guard (told the scheme)
accepts and the scheme blows up in is a failing record of that scheme.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from bedload.coupling import (
    BEDLOAD_SCHEME,
    CAPPED_HYDRO_SCHEME,
    CONVERGED_SCHEME,
    HYDRO_SCHEME,
    CouplingParameters,
    check_stability,
)
from bedload.dem.contacts import ContactLaw
from bedload.errors import ConfigError
from bedload.scenes.settling_sphere import SettlingSetup, settle, settling_model
from bedload.validation import Record, compare, validation_case

REFERENCE = {"density_ratio": 2.5, "cfl": 0.5, "dt_dem_over_tcol": 1.0 / 50.0, "ibm_thickness": 1.3}
SWEEPS = {
    "density_ratio": [0.1, 0.2, 0.3, 0.5, 1.0, 1.16, 1.5, 2.5, 10.0],
    "cfl": [0.25, 0.5, 0.75, 1.0, 1.5, 2.0],
    "dt_dem_over_tcol": [1 / 50, 1 / 20, 1 / 10, 1 / 5, 1 / 2, 1.0],
    "ibm_thickness": [0.5, 1.0, 1.3, 2.0, 3.0],
}
QUICK = {"density_ratio": [0.5, 1.16, 2.5], "cfl": [0.25], "dt_dem_over_tcol": [1 / 10],
         "ibm_thickness": [2.0]}
SOURCE = "criterion: healthy state to t_end and no spurious kinetic-energy gain (module docstring)"
SCHEME_MAP = {
    "paper": CouplingParameters(),
    "bedload scheme": BEDLOAD_SCHEME,
    "converged": CONVERGED_SCHEME,
    "converged, α increment": replace(CONVERGED_SCHEME, increment="alpha"),
    "converged, hydrodynamic virtual mass": HYDRO_SCHEME,
    "converged, capped, hydrodynamic virtual mass": CAPPED_HYDRO_SCHEME,
}
"""The schemes of ``stability_scheme_map`` (the IBM thickness of each is the column's 1.3)."""
MAP_DENSITY_RATIOS = (0.3, 0.5, 1.0, 1.16, 1.5, 2.5, 10.0)
MAP_CFLS = (0.25, 0.5, 1.0)


def stability_run(point: dict[str, float], refused: bool = False,
                  scheme: CouplingParameters = CouplingParameters()) -> tuple[bool, str | None, float]:
    """(stable, problem, wall seconds) of the column run at ``point`` with the coupling
    ``scheme`` (its thickness replaced by the point's)."""
    r = point["density_ratio"]
    nu = 0.1
    gravity = 18.0 * nu / abs(r - 1.0) if r != 1.0 else 1.0
    s = SettlingSetup(r, 1.0 / nu, gravity, (4.0, 8.0, 4.0), 3.0 if r >= 1.0 else 5.0, True)
    law = ContactLaw(restitution=0.97, t_col=0.05)
    params = replace(scheme, thickness=point["ibm_thickness"])
    model = settling_model(s, 5, params, law, 1.0 / point["dt_dem_over_tcol"], cfl=point["cfl"],
                           refuse_unstable=not refused)
    run = settle(model, 4.0, dt_max=1.0)
    if run.problem is not None:
        return False, run.problem, run.wall_s
    mass = r * math.pi / 6.0
    energy = 0.5 * mass * run.velocity**2
    released = abs(r - 1.0) * math.pi / 6.0 * gravity * float(np.max(np.abs(run.height - run.height[0])))
    if float(np.max(energy)) > 1.5 * released + 1e-12:
        return False, "kinetic energy above the energy released: spurious gain", run.wall_s
    return True, None, run.wall_s


def refused_by_guard(point: Mapping[str, float],
                     scheme: CouplingParameters = CouplingParameters()) -> bool:
    """Whether ``check_stability`` refuses the column run at ``point`` with ``scheme``."""
    try:
        check_stability(point["density_ratio"], point["cfl"], point["dt_dem_over_tcol"],
                        point["ibm_thickness"], scheme)
    except ConfigError:
        return True
    return False


def _sweep(name: str, form: Mapping[str, Any]) -> list[Record]:
    """The runs along ``form[name]``; the configurations the code refuses are run (with the
    check bypassed) only with ``form["map_refused"]``."""
    records = []
    for value in form[name]:
        point = dict(REFERENCE, **{name: value})
        refused = refused_by_guard(point)
        if refused and not form["map_refused"]:
            continue
        stable, problem, wall = stability_run(point, refused)
        ordered = {name: value, **{k: v for k, v in point.items() if k != name}}
        expected = 0.0 if refused else 1.0
        records.append(compare(
            f"stability_{name}", "stable", "range", 1.0 if stable else 0.0, [expected, expected],
            None, SOURCE,
            resolution=5, wall_s=wall, parameters={**ordered, "refused": refused, "problem": problem or ""},
        ))
    return records


def _register(name: str, title: str) -> None:
    validation_case(
        f"stability_{name}", title=title, reference_source=SOURCE,
        tolerance_note="stable (1) where the code accepts the configuration, unstable (0) where it "
        "refuses it; see the module docstring",
        topic="stability", quick={name: QUICK[name], "map_refused": False},
        full={name: SWEEPS[name], "map_refused": True},
    )(lambda form: _sweep(name, form))


_register("density_ratio", "Coupling stability against the density ratio r")
_register("cfl", "Coupling stability against the CFL target")
_register("dt_dem_over_tcol", "Coupling stability against Δt_DEM/t_col")
_register("ibm_thickness", "Coupling stability against the IBM thickness Δ_α/Δx")


@validation_case(
    "stability_scheme_map",
    title="Coupling stability of each scheme over density ratio × CFL target (one grain, column)",
    reference_source=SOURCE,
    tolerance_note="stable (1) where the code accepts the configuration, unstable (0) where it "
    "refuses it, for every scheme; see the module docstring",
    topic="stability",
    quick={"schemes": list(SCHEME_MAP), "density_ratios": [1.16, 2.5], "cfls": [0.5],
           "map_refused": False},
    full={"schemes": list(SCHEME_MAP), "density_ratios": list(MAP_DENSITY_RATIOS),
          "cfls": list(MAP_CFLS), "map_refused": True},
)
def scheme_map(form: Mapping[str, Any]) -> list[Record]:
    records = []
    for scheme in form["schemes"]:
        for r in form["density_ratios"]:
            for cfl in form["cfls"]:
                point = dict(REFERENCE, density_ratio=r, cfl=cfl)
                refused = refused_by_guard(point, SCHEME_MAP[scheme])
                if refused and not form["map_refused"]:
                    continue
                stable, problem, wall = stability_run(point, refused, SCHEME_MAP[scheme])
                records.append(compare(
                    "stability_scheme_map", "stable", "range", 1.0 if stable else 0.0,
                    [0.0, 0.0] if refused else [1.0, 1.0], None, SOURCE, resolution=5, wall_s=wall,
                    parameters={"density_ratio": r, "cfl": cfl, "scheme": scheme,
                                "refused": refused, "problem": problem or ""}))
    return records
