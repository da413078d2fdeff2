"""The bedload scene's time step at low Re_p: the fixed-bed flow the grains are released into
(docs/coupling.md, "Time step, health, refusal").

At Re_p = 0.1 the scene's Δt (advective CFL, the grains' CFL, ``dt_max``) gives ν Δt/Δx²
of order ten, where the forcing subloop of eq. (3) leaves a slip that grows with Δt
(docs/ibm.md): the fluid then penetrates the held bed more. The case builds the scene on a
small box at Re_p = 0.1, runs its initialisation (dry settling, the bed held while the Couette
flow develops, stopped at the same ``couette_max_time`` in both runs unless steady before) with
the scene's own Δt rule and with ``dt_max`` limiting Δt to a tenth of the
scene's, and compares the x–z mean streamwise velocity profiles at the release. The full form
repeats the comparison with ``dt_max`` set to ν Δt/Δx² = 0.5 and 0.125, the accuracy limit a
user can impose. Tolerance: the accuracy the fluid's Couette start-up is held to
(``fluid_couette_startup``), 1e-3 of the lid speed U at every height, written before the run.

A second case, ``bedload_release_converged_forcing``, repeats the comparison at the scene's Δt
with the converged forcing (``[ibm] forcing = "converged"``, whose steady state does not depend
on Δt) and the fluid's scheme unchanged: it tells the forcing's share of the error from
Crank–Nicolson's (the grains are held, so the dense-bed instability of that forcing does not
arise).
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from bedload import build_simulation, load_config
from bedload.scenes.bedload_couette import tiny_case
from bedload.validation import Record, compare, validation_case

CASE = "bedload_release_time_step"
CONVERGED_CASE = "bedload_release_converged_forcing"
TOLERANCE = 1e-3
TOLERANCE_NOTE = (f"max |Δ⟨u_x⟩| <= {TOLERANCE:g} U at every height (the accuracy of the Couette "
                  "start-up, fluid_couette_startup)")
REFERENCE_SOURCE = ("the same scene with Δt limited to a tenth of the scene's (a self-convergence "
                    "reference)")


def release_profile(reynolds: float, cells_per_d: int, couette_max_time: float,
                    dt_max: float, forcing: str = "subloops") -> tuple[np.ndarray, float, float]:
    """(x–z mean u_x at the cell-centre heights, lid speed U, the Δt the scene takes once
    started: its derived ``dt``, at most ``dt_max``) after the initialisation of the scene's
    tiny case (``bedload.scenes.bedload_couette.tiny_case``) at Re_p = ``reynolds`` with the
    ``[ibm] forcing`` scheme ``forcing``."""
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "release.toml"
        path.write_text(tiny_case(
            run={"t_end": 1.0, "output": str(Path(scratch) / "release.h5"), "checkpoint_interval": 0,
                 "dt_max": dt_max, "seed": 3},
            physics={"reynolds": reynolds}, grid={"cells_per_d": cells_per_d},
            init={"couette_max_time": couette_max_time}, ibm={"forcing": forcing}))
        config = load_config(path)
        sim = build_simulation(config)
        sim.prepare()
        model = sim.model
        profile = np.asarray(model.snapshot()["planes/eps_u"])[:, 0]
        return (profile, float(model.fluid.grid.wall_velocity[1][1][0]),
                min(dt_max, float(config.derived["dt"])))


@validation_case(
    CASE,
    title="Bedload scene at Re_p = 0.1: the flow at the release against a ten times smaller Δt",
    reference_source=REFERENCE_SOURCE,
    tolerance_note=TOLERANCE_NOTE,
    topic="coupling",
    quick={"reynolds": 0.1, "cells_per_d": 4, "couette_max_time": 2.0, "viscous_numbers": []},
    full={"reynolds": 0.1, "cells_per_d": 4, "couette_max_time": 5.0, "viscous_numbers": [0.5, 0.125]},
)
def release_time_step(form: Mapping[str, Any]) -> list[Record]:
    """The scene's Δt, then (full form) ``dt_max`` set to each ν Δt/Δx² of ``viscous_numbers``:
    how the error falls as the limit a user can set tightens."""
    nu_over_dx2 = form["reynolds"] ** -1 * form["cells_per_d"] ** 2  # ν/Δx² in units of Γ̇
    limits = [("scene dt", 1e9)] + [(f"nu dt/dx^2 = {s:g}", s / nu_over_dx2)
                                     for s in form["viscous_numbers"]]
    return [_against_tenth_dt(CASE, form, label, dt_max, "subloops") for label, dt_max in limits]


@validation_case(
    CONVERGED_CASE,
    title="Bedload scene at Re_p = 0.1 with the converged forcing: the flow at the release "
    "against a ten times smaller Δt",
    reference_source=REFERENCE_SOURCE,
    tolerance_note=TOLERANCE_NOTE,
    topic="coupling",
    quick={"reynolds": 0.1, "cells_per_d": 4, "couette_max_time": 2.0},
    full={"reynolds": 0.1, "cells_per_d": 4, "couette_max_time": 5.0},
)
def release_converged_forcing(form: Mapping[str, Any]) -> list[Record]:
    """The scene's Δt and viscous scheme with ``[ibm] forcing = "converged"``."""
    return [_against_tenth_dt(CONVERGED_CASE, form, "scene dt, converged forcing", 1e9, "converged")]


def _against_tenth_dt(case: str, form: Mapping[str, Any], label: str, dt_max: float,
                      forcing: str) -> Record:
    """Record of the largest difference between the release profiles at Δt = min(scene's,
    ``dt_max``) and at a tenth of it."""
    args = (form["reynolds"], form["cells_per_d"], form["couette_max_time"])
    start = time.perf_counter()
    coarse, lid, coarse_dt = release_profile(*args, dt_max=dt_max, forcing=forcing)
    fine_dt_max = coarse_dt / 10.0
    fine, _, _ = release_profile(*args, dt_max=fine_dt_max, forcing=forcing)
    return compare(
        case, f"max |u_x({label}) - u_x(dt/10)| / U at the release", "bound",
        float(np.max(np.abs(coarse - fine))) / lid, 0.0, TOLERANCE, "self-convergence in Δt",
        resolution=form["cells_per_d"], wall_s=time.perf_counter() - start,
        parameters={"reynolds": form["reynolds"], "dt": coarse_dt, "fine_dt_max": fine_dt_max,
                    "couette_max_time": form["couette_max_time"], "forcing": forcing})
