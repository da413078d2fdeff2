"""``bedload bench viscous``: the reference coupled box with each viscous scheme at its own Δt.

What a user waits for is the wall time per simulated 1/Γ̇, and the fluid's viscous scheme sets
the Δt: at Re_p = 1, d/Δx = 10 the ``y`` scheme is held to the explicit x and z viscous limit,
the fully implicit schemes (``factored``, ``all``) to the lid's CFL limit, twice as long. Each
entry times ``bedload.bench.coupled.measure`` (the reference box, the bedload scene's coupling
scheme, the Δt the model chooses with that fluid scheme) in CPU time of one thread
(``time.process_time``), so that the ratios survive a shared machine where wall times mostly
measure the load; the schemes alternate over ``ROUNDS`` rounds and each entry holds the medians.
The last entry is the ``y`` scheme on the grid stretched in y above the bed.
``ratio_to_y``: time per 1/Γ̇ over that of the ``y`` scheme, every-substep markers, uniform grid;
``step_ratio_to_y``: the same for the time per step (what an implicit direction adds to a
coupled step, where the markers, the forcing, the loads and the DEM cost the same).
"""

from __future__ import annotations

import os
import statistics
import time
from dataclasses import replace
from typing import Any

import numba

from bedload.bench import bench_scene
from bedload.bench.coupled import STRETCH_GROWTH, measure
from bedload.coupling import BEDLOAD_SCHEME

ROUNDS = 3
VARIANTS = (("y", True, 1.0), ("explicit", True, 1.0), ("factored", True, 1.0), ("all", True, 1.0),
            ("factored", False, 1.0), ("y", True, STRETCH_GROWTH))
"""(fluid scheme, markers rebuilt every substep, ``y_growth``) of each entry: the last on the grid
stretched in y above the bed (``bench.coupled.reference_model``)."""


@bench_scene("viscous")
def run(quick: bool) -> list[dict[str, Any]]:
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    rounds: dict[tuple[str, bool, float], list[dict[str, Any]]] = {v: [] for v in VARIANTS}
    loads = []
    try:
        for _ in range(1 if quick else ROUNDS):
            for viscous, every, growth in VARIANTS:
                params = replace(BEDLOAD_SCHEME, markers_every_substep=every)
                rounds[(viscous, every, growth)].append(measure(quick, params, clock=time.process_time,
                                                                viscous=viscous, y_growth=growth))
                loads.append(os.getloadavg()[0])
    finally:
        numba.set_num_threads(before)
    base = statistics.median(e["wall_s_per_time_unit"] for e in rounds[VARIANTS[0]])
    base_step = statistics.median(e["ms_per_step"] for e in rounds[VARIANTS[0]])
    out = []
    for (viscous, every, growth), entries in rounds.items():
        per_unit = statistics.median(e["wall_s_per_time_unit"] for e in entries)
        out.append({
            "label": f"{entries[0]['cells']} cells, bedload coupling scheme, markers "
                     f"{'every substep' if every else 'once per step'}, viscous {viscous}"
                     + (f", y stretched (growth {growth:g})" if growth > 1.0 else ""),
            "viscous_scheme": viscous, "markers_every_substep": every, "y_growth": growth,
            "cells": entries[0]["cells"],
            "threads": 1, "clock": "process_time", "dt": entries[0]["dt"],
            "ms_per_step": statistics.median(e["ms_per_step"] for e in entries),
            "cpu_s_per_time_unit": per_unit, "ratio_to_y": per_unit / base,
            "step_ratio_to_y": statistics.median(e["ms_per_step"] for e in entries) / base_step,
            "rounds_cpu_s_per_time_unit": [e["wall_s_per_time_unit"] for e in entries],
            "load_average_range": [min(loads), max(loads)],
        })
    return out
