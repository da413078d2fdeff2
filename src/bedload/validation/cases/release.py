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
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from bedload.scenes.bedload_couette import tiny_case
from bedload.validation import Record, compare, validation_case

CASE = "bedload_release_time_step"
TOLERANCE = 1e-3


def release_profile(reynolds: float, cells_per_d: int, couette_max_time: float,
                    dt_max: float) -> tuple[np.ndarray, float, float]:
    """(x–z mean u_x at the cell-centre heights, lid speed U, the Δt the scene takes once
    started: its derived ``dt``, at most ``dt_max``) after the initialisation of the scene's
    tiny case (``bedload.scenes.bedload_couette.tiny_case``) at Re_p = ``reynolds``."""
    from bedload import build_simulation, load_config

    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "release.toml"
        path.write_text(tiny_case(
            run={"t_end": 1.0, "output": str(Path(scratch) / "release.h5"), "checkpoint_interval": 0,
                 "dt_max": dt_max, "seed": 3},
            physics={"reynolds": reynolds}, grid={"cells_per_d": cells_per_d},
            init={"couette_max_time": couette_max_time}))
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
    reference_source="the same scene with Δt limited to a tenth of the scene's (a self-convergence "
    "reference)",
    tolerance_note=f"max |Δ⟨u_x⟩| <= {TOLERANCE:g} U at every height (the accuracy of the Couette "
    "start-up, fluid_couette_startup)",
    topic="stability",
    quick={"reynolds": 0.1, "cells_per_d": 4, "couette_max_time": 2.0, "viscous_numbers": []},
    full={"reynolds": 0.1, "cells_per_d": 4, "couette_max_time": 5.0, "viscous_numbers": [0.5, 0.125]},
)
def release_time_step(form: Mapping[str, Any]) -> list[Record]:
    """The scene's Δt, then (full form) ``dt_max`` set to each ν Δt/Δx² of ``viscous_numbers``:
    how the error falls as the limit a user can set tightens."""
    args = (form["reynolds"], form["cells_per_d"], form["couette_max_time"])
    nu_over_dx2 = form["reynolds"] ** -1 * form["cells_per_d"] ** 2  # ν/Δx² in units of Γ̇
    limits = [("scene dt", 1e9)] + [(f"nu dt/dx^2 = {s:g}", s / nu_over_dx2)
                                     for s in form["viscous_numbers"]]
    records = []
    for label, dt_max in limits:
        start = time.perf_counter()
        coarse, lid, coarse_dt = release_profile(*args, dt_max=dt_max)
        fine_dt_max = coarse_dt / 10.0
        fine, _, _ = release_profile(*args, dt_max=fine_dt_max)
        records.append(compare(
            CASE, f"max |u_x({label}) - u_x(dt/10)| / U at the release", "bound",
            float(np.max(np.abs(coarse - fine))) / lid, 0.0, TOLERANCE, "self-convergence in Δt",
            resolution=form["cells_per_d"], wall_s=time.perf_counter() - start,
            parameters={"reynolds": form["reynolds"], "dt": coarse_dt, "fine_dt_max": fine_dt_max,
                        "couette_max_time": form["couette_max_time"]}))
    return records
