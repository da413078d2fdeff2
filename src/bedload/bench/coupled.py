"""``bedload bench coupled``: the reference bedload box, fluid + IBM + DEM.

40 × 200 × 40 cells (box 4 × 20 × 4 d, Δx = d/10), 170 grains (5 % dispersion) on a jittered
body-centred lattice (solid fraction 0.44, ``body_centred_bed``) above a rough wall of fixed half-grains, Re_p = 1, θ = 0.67,
r = 2.5 (units d, 1/Γ̇, ρ_f: η_f = 1, g = 1/((r − 1)θ)), two forcing subloops, t_col =
10⁻³ sqrt(d/g), Δt_DEM = t_col/50, top wall at 10 Γ̇d, linear initial profile above the bed.
A fixed number of coupled steps of the Δt the model chooses (CFL 0.5 unless the entry says another) is timed after a warm-up
(``ms_per_step`` their mean, also their median and minimum: the machine is shared), in
``ROUNDS`` rounds of every configuration, the entry the median round (``median_round``);
the breakdown is the loop's own timer scopes (``CoupledModel.timers``, wall time and not the
``clock`` argument): ``markers``, ``predictor`` (explicit terms and predictor),
``forcing`` (eq. 3), ``viscous_solves`` (Crank–Nicolson), ``projections``, ``loads`` (the
fluid-momentum integrals and eqs. 6–7), ``dem`` (the subcycles), ``other`` (the rest of the
step: bookkeeping, Python between the kernels) and ``output_per_snapshot`` (one snapshot:
particles, stresslets, contact moments, planes; not part of a step). ``floor_ms_per_step`` is
the memory-bandwidth floor of the step measured right after it (``bench._floor``: a triad over
the step's arrays once per substep) and ``ratio_to_floor`` the step's multiple of it. ``wall_s_per_time_unit`` = time per step / Δt,
the cost of a simulated 1/Γ̇ at the Δt the model chooses. Entries on the reduced box of the
d/Δx = 5 reproduction (``REDUCED_CELLS_PER_D``) time the bedload scene's scheme, the paper's
and the converged forcing (``CONVERGED_SCHEME``, also with two increments, ``CAPPED_SCHEME`` and
``HYDRO_SCHEME``, the forms stable in the dense bed), which has entries on the reference box too,
beside the paper's; ``default`` marks the entries of the bedload
scene's own scheme.
"""

from __future__ import annotations

import math
import os
import statistics
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numba
import numpy as np

from bedload.bench import bench_scene
from bedload.bench._floor import step_floor
from bedload.coupling import (
    BEDLOAD_SCHEME,
    CAPPED_HYDRO_SCHEME,
    CAPPED_SCHEME,
    CONVERGED_SCHEME,
    HYDRO_SCHEME,
    CoupledModel,
    CouplingParameters,
    reduced_gravity,
)
from bedload.dem import packing
from bedload.dem.contacts import ContactLaw
from bedload.dem.particles import FIXED, FREE, Particles
from bedload.dem.system import DemSystem
from bedload.dem.walls import FlatWall
from bedload.fluid.model import FluidModel
from bedload.fluid.stepper import choose_scheme
from bedload.grid import Grid, stretched_y_faces
from bedload.ibm import ForcingSums

BOX = (4.0, 20.0, 4.0)
CELLS_PER_D = 10
PARTICLES = 170
DENSITY_RATIO = 2.5
SHIELDS = 0.67
REYNOLDS = 1.0
WALL_SPEED = 10.0
STRETCH_ABOVE_BED = 3.0
"""Height (d) above the bed top with Δy = Δx in the stretched entries (the scene's default
``[grid] y_uniform_above_bed``)."""
STRETCH_GROWTH = 1.1
STRETCH_MAX_RATIO = 4.0
REDUCED_CELLS_PER_D = 5
"""The reduced box of the d/Δx = 5 reproduction (configs/reproduction/rep1_theta067_dx5.toml):
per cell it costs more than the reference box, so it is an entry of its own."""


CAPPED_HYDRO_ONCE = replace(CAPPED_HYDRO_SCHEME, markers_every_substep=False)
"""The converged forcing's bed form with the markers placed once per fluid step."""


def reference_model(cells_per_d: int = CELLS_PER_D, seed: int = 1,
                    params: CouplingParameters = CouplingParameters(), viscous: str = "auto",
                    cfl: float = 0.5, y_growth: float = 1.0) -> CoupledModel:
    """The reference coupled box (module docstring), ready to step; ``viscous``: the fluid's
    scheme (``auto``: its cost rule, as the bedload scene); ``cfl``: the advective CFL target; ``y_growth`` > 1: the grid stretched in y above the bed top plus
    ``STRETCH_ABOVE_BED`` (``bedload.grid.stretched_y_faces``, cells capped at
    ``STRETCH_MAX_RATIO`` Δx), as ``[grid] y_growth`` does."""
    g = 1.0 / ((DENSITY_RATIO - 1.0) * SHIELDS * REYNOLDS)
    eta = 1.0 / REYNOLDS
    law = ContactLaw(0.7, 1e-3 / math.sqrt(g), 0.2857, 0.25)
    rng = np.random.default_rng(seed)
    wall_d, wall_pos = packing.rough_wall(BOX[0], BOX[2], 1.0, 0.05, rng)
    diameters = packing.polydisperse_diameters(PARTICLES, 1.0, 0.05, rng)
    kinds = np.concatenate([np.full(wall_d.shape[0], FIXED), np.full(PARTICLES, FREE)])
    particles = Particles(np.concatenate([wall_d, diameters]),
                          np.vstack([wall_pos, body_centred_bed(PARTICLES, rng)]), DENSITY_RATIO, kinds)
    gravity = (0.0, -g, 0.0)
    dem = DemSystem(particles, law, reduced_gravity(gravity, DENSITY_RATIO), BOX[0], BOX[2],
                    (FlatWall(0.0, "bottom"),))
    cells = [round(b * cells_per_d) for b in BOX]
    p = dem.particles
    bed_top = float(np.max(p.position[:, 1] + p.radius))
    faces = None
    if y_growth > 1.0:
        uniform = math.ceil((bed_top + STRETCH_ABOVE_BED) * cells_per_d)
        faces = stretched_y_faces(uniform, 1.0 / cells_per_d, BOX[1], y_growth, STRETCH_MAX_RATIO)
        cells[1] = len(faces) - 1
    zero = (0.0, 0.0, 0.0)
    grid = Grid(tuple(cells), 1.0 / cells_per_d, (True, False, True),
                ((zero, zero), (zero, (WALL_SPEED, 0.0, 0.0)), (zero, zero)), y_faces=faces)
    scheme = choose_scheme(grid, eta, WALL_SPEED, cfl, np.inf) if viscous == "auto" else viscous
    fluid = FluidModel(grid, eta, 1.0, scheme=scheme, cfl=cfl)
    fluid.set_velocity((
        lambda x, y, z: WALL_SPEED * np.clip((y - bed_top) / (BOX[1] - bed_top), 0.0, 1.0),
        lambda x, y, z: 0.0 * y, lambda x, y, z: 0.0 * y,
    ))
    return CoupledModel(fluid, dem, params,
                        gravity, (0.0, BOX[1], 0.0))


def body_centred_bed(count: int, rng: np.random.Generator) -> np.ndarray:
    """Centres on a body-centred cubic lattice of 3 × 3 cells per layer in the 4 × 4 box
    (nearest distance 1.155 d > the largest grain), slightly jittered, from y = 1.1 d up."""
    a = BOX[0] / 3.0
    out = []
    layer = 0
    while len(out) < count:
        shift = 0.5 * a * (layer % 2)
        for i in range(3):
            for k in range(3):
                out.append((i * a + shift, 1.1 + 0.5 * a * layer, k * a + shift))
        layer += 1
    centres = np.array(out[:count])
    return centres + rng.uniform(-0.02, 0.02, centres.shape)


ROUNDS = 3
"""Rounds of the full form: every configuration measured once per round, the rounds one after
another, so a change of load hits all configurations alike; the entry is the round of median
``ms_per_step``, with every round's value beside it."""


@bench_scene("coupled")
def run(quick: bool) -> list[dict[str, Any]]:
    """The paper's scheme with markers rebuilt every substep (the default) and once per step,
    the converged forcing (``CONVERGED_SCHEME``, ``CAPPED_SCHEME``, ``HYDRO_SCHEME``, the last
    and ``CAPPED_HYDRO_SCHEME`` also with factored viscous terms at CFL 1 on both boxes: the
    converged reproduction's settings; ``CAPPED_HYDRO_SCHEME`` there also with the markers once
    per step, without and with the resolved-gap lubrication below one cell), and the bedload scene's
    default (3 forcing subloops, each but the last ended by a projection; docs/coupling.md
    "Stability"); on the reduced box the bedload scene's default, the paper's scheme and the
    converged forcing with one increment and with two (the default of ``forcing_subloops``, a
    subloop projection between them), ``CAPPED_SCHEME`` and ``HYDRO_SCHEME``; in ``ROUNDS`` rounds (one in the
    quick form)."""
    paper = CouplingParameters()
    configurations = [
        *({"params": p} for p in (paper, CouplingParameters(markers_every_substep=False),
                                   CONVERGED_SCHEME, CAPPED_SCHEME, HYDRO_SCHEME, BEDLOAD_SCHEME)),
        *({"params": p, "cells_per_d": REDUCED_CELLS_PER_D}
          for p in (BEDLOAD_SCHEME, paper, CONVERGED_SCHEME, replace(CONVERGED_SCHEME, forcing_subloops=2),
                    CAPPED_SCHEME, HYDRO_SCHEME)),
        *({"params": p, "viscous": "factored", "cfl": 1.0, "cells_per_d": n}
          for p in (HYDRO_SCHEME, CAPPED_HYDRO_SCHEME, CAPPED_HYDRO_ONCE,
                    replace(CAPPED_HYDRO_ONCE, lubrication=True, lubrication_cutoff=1.0))
          for n in (CELLS_PER_D, REDUCED_CELLS_PER_D)),
        *({"params": p, "viscous": "factored"}
          for p in (BEDLOAD_SCHEME, replace(BEDLOAD_SCHEME, markers_every_substep=False))),
        *({"params": BEDLOAD_SCHEME, "viscous": "factored", "cfl": 1.0, "cells_per_d": n}
          for n in (CELLS_PER_D, REDUCED_CELLS_PER_D)),
        *({"params": BEDLOAD_SCHEME, "y_growth": STRETCH_GROWTH, "cells_per_d": n}
          for n in (CELLS_PER_D, REDUCED_CELLS_PER_D)),
    ]
    rounds: list[list[dict[str, Any]]] = [[] for _ in configurations]
    for _ in range(1 if quick else ROUNDS):
        for measured, configuration in zip(rounds, configurations, strict=True):
            measured.append({**measure(quick, **configuration), "load_average_1min": os.getloadavg()[0]})
    entries = [median_round(measured) for measured in rounds]
    for e in entries:
        e["default"] = (e["forcing"] == BEDLOAD_SCHEME.forcing
                        and e["forcing_subloops"] == BEDLOAD_SCHEME.forcing_subloops
                        and e["subloop_projection"] == BEDLOAD_SCHEME.subloop_projection
                        and e["markers_every_substep"] and e["viscous_requested"] == "auto"
                        and e["cfl"] == 0.5 and e["y_growth"] == 1.0)
    return entries


def median_round(measured: list[dict[str, Any]]) -> dict[str, Any]:
    """The entry of the round whose ``ms_per_step`` is the median (the lower middle of an even
    count), with every round's ``ms_per_step`` and load average beside it."""
    ordered = sorted(measured, key=lambda e: e["ms_per_step"])
    entry = dict(ordered[(len(ordered) - 1) // 2])
    entry["ms_per_step_rounds"] = [e["ms_per_step"] for e in measured]
    entry["load_average_rounds"] = [e["load_average_1min"] for e in measured]
    entry["rounds"] = len(measured)
    return entry


def ibm_kernel_times(repeats: int = 20, cold: bool = False,
                     clock: Callable[[], float] = time.process_time) -> dict[str, float]:
    """Milliseconds per call of the IBM pieces of a step on the reference box after two steps,
    each alone: ``forcing`` (eq. 3 on the three components), ``markers`` (the three velocity
    sets) and ``moments`` (``field_moments``). ``cold`` streams 256 MB through the caches
    before every call, as the fluid's passes do between them inside a step (the IBM kernels
    are bound by the memory they read there); warm, they run back to back. Not part of
    ``bedload bench``: a tool for comparing kernel versions (docs/coupling.md "Performance")."""
    model = reference_model()
    for _ in range(2):
        model.time_step(model.stable_dt())
    ibm, p = model.ibm, model.dem.particles
    fields = [np.array(a) for a in model.fluid.velocity]
    force = [np.zeros_like(a) for a in fields]
    flush = np.ones(32_000_000) if cold else None
    calls = {
        "forcing": lambda: ibm.add_forcing(fields, p.velocity, p.omega, 1e-3, force,
                                           ForcingSums.zeros(p.n)),
        "markers": model.place_markers,
        "moments": lambda: ibm.field_moments(fields),
    }
    out = {}
    for name, call in calls.items():
        call()
        total = 0.0
        for _ in range(repeats):
            if flush is not None:
                flush.sum()
            start = clock()
            call()
            total += clock() - start
        out[name] = 1e3 * total / repeats
    return out


def measure(quick: bool, params: CouplingParameters = CouplingParameters(),
            clock: Callable[[], float] = time.perf_counter,
            cells_per_d: int = CELLS_PER_D, viscous: str = "auto", cfl: float = 0.5,
            y_growth: float = 1.0) -> dict[str, Any]:
    """One entry of the benchmark (module docstring), the fluid with ``viscous`` (its Δt is the
    one the model chooses with that scheme and the CFL target ``cfl``). ``clock`` times it: wall time by default;
    ``time.process_time`` (the CPU time of the process) compares code versions on a shared
    machine with one thread (``NUMBA_NUM_THREADS=1``), where wall times mostly measure the load."""
    steps = 2 if quick else 10
    model = reference_model(REDUCED_CELLS_PER_D if quick else cells_per_d, params=params, viscous=viscous,
                            cfl=cfl, y_growth=y_growth)
    model.time_step(model.stable_dt())  # warm-up: compilation, first list build
    model.timers.reset()
    total_dt = 0.0
    step_times = []
    start = clock()
    for _ in range(steps):
        t0 = clock()
        dt = model.stable_dt()
        model.time_step(dt)
        step_times.append(clock() - t0)
        total_dt += dt
    wall = clock() - start
    out_start = clock()
    model.snapshot()
    output = clock() - out_start
    ms = 1e3 * wall / steps
    breakdown = {k: 1e3 * v / steps for k, v in sorted(model.timers.totals.items())}
    breakdown["other"] = ms - sum(v for k, v in breakdown.items())
    breakdown["output_per_snapshot"] = 1e3 * output
    cells = math.prod(model.fluid.grid.cells)
    floor = step_floor(model, cells)
    n = model.dem.particles.n
    dem_steps = total_dt / model.dem.dt_dem
    markers = "markers every substep" if params.markers_every_substep else "markers once per step"
    if params.lubrication:
        markers += (f", lubrication below {params.lubrication_cutoff:g} Δx"
                    if params.lubrication_cutoff > 0 else ", lubrication (D1 to R/2)")
    if params.forcing == "converged":
        subloops = (f"converged forcing ({params.increment} increment, {params.mass_source} mass "
                    f"source), {params.forcing_subloops} increment") + (
            "s (a projection between them)" if params.forcing_subloops > 1 else "") + (
            f", hydrodynamic virtual mass C_h = {params.hydro_virtual_mass:g}"
            if params.hydro_virtual_mass > 0 else "")
    else:
        subloops = f"{params.forcing_subloops} forcing subloops" + (
            " (each but the last ended by a projection)" if params.subloop_projection else "")
    return {
        "label": f"{model.fluid.grid.cells[0]}x{model.fluid.grid.cells[1]}x{model.fluid.grid.cells[2]}, "
                 f"{n} grains ({PARTICLES} mobile), {subloops}, {markers}, "
                 f"scheme {model.fluid.scheme}" + (f", CFL {cfl:g}" if cfl != 0.5 else "")
                 + (f", y stretched (growth {y_growth:g})" if y_growth > 1.0 else ""),
        "forcing_subloops": params.forcing_subloops, "subloop_projection": params.subloop_projection,
        "markers_every_substep": params.markers_every_substep, "forcing": params.forcing,
        "lubrication": params.lubrication,
        "increment": params.increment if params.forcing == "converged" else None,
        "mass_source": params.mass_source if params.forcing == "converged" else None,
        "hydro_virtual_mass": params.hydro_virtual_mass,
        "viscous_requested": viscous, "viscous_scheme": model.fluid.scheme, "cfl": cfl,
        "y_growth": y_growth, "uniform_top": model.fluid.grid.uniform_top,
        "cells": cells, "particles": n, "threads": numba.get_num_threads(),
        "threading_layer": numba.threading_layer(),
        "ms_per_step": ms, "ms_per_step_median": 1e3 * statistics.median(step_times),
        "ms_per_step_min": 1e3 * min(step_times), "us_per_step": 1e3 * ms,
        "ns_per_cell_step": 1e6 * ms / cells, "ns_per_particle_step": 1e6 * ms / n,
        "wall_s_per_time_unit": wall / total_dt, "wall_s": wall,
        "dem_steps_per_fluid_step": dem_steps / steps,
        "breakdown": breakdown, "steps": steps, "dt": total_dt / steps,
        **floor, "ratio_to_floor": ms / floor["floor_ms_per_step"],
    }
