"""Scene kind ``periodic_array``: Stokes flow through a simple-cubic array of fixed spheres.

One fixed sphere of diameter d at the centre of a triply periodic cube of side L, the flow
driven by a uniform body force (a mean pressure gradient G = −∂⟨P⟩/∂x per unit mass) applied
everywhere. The solid fraction φ = π d³/(6 L³) sets L = d (π/(6φ))^{1/3}; the grid has
n = round(L · cells_per_d / d) cells per side and d is then adjusted so that φ is exact.

Measured (Zick & Homsy 1982): K = F/(6π η a U), F the total force per sphere — at steady state
the IBM force balances the body force on the whole cell, F = ρ_f G L³, which includes the
mean-pressure-gradient force on the particle volume — and U = L⁻³ ∫ (1 − α) u dv the
superficial velocity. Units: L, ν = η/ρ_f = 1, G = 1. The time step is Δt = σ Δx²/ν (σ =
``viscous_number``).

``bedload run``: the run file's series are the force F, U and K every ``series_interval``; U is
checked every round(0.01 L²/ν / Δt) steps and with ``[run] steady_tolerance`` > 0 the run stops once it changes
by less than that (relative) per L²/ν, else at ``t_end`` (in L²/ν). The summary line gives K.
``drag_coefficient`` (the validation case) uses the same test with its tolerance per check.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from bedload.coupling import CouplingParameters
from bedload.grid import Grid
from bedload.scenes import SceneKind, register_kind
from bedload.scenes._common import coupling_parameters
from bedload.scenes._ibm_common import (
    IBM_SECTION,
    STEADY_RUN_SECTION,
    SteadyMonitor,
    attach_scene_output,
    check_steps,
    coupled_model,
    steady_note,
    viscous_step_simulation,
)
from bedload.schema import Key, Section

if TYPE_CHECKING:
    from bedload.config import Config

CHECK_INTERVAL = 0.01
"""L²/ν between two checks of U for steady state."""

ARRAY = Section(
    "array",
    (
        Key("solid_fraction", float, 0.064, "", "φ = π d³/(6 L³)", low=0, open_low=True, high=0.5236),
        Key("cells_per_d", float, 10.0, "", "target d/Δx (the grid rounds L/Δx)", low=2),
        Key("viscous_number", float, 0.5, "", "Δt ν/Δx²", low=0, open_low=True),
    ),
    doc="Simple-cubic array of fixed spheres in Stokes flow (Zick & Homsy 1982).",
    required=True,
)


@dataclass(frozen=True)
class DragResult:
    """K and what it came from."""

    K: float
    force: float
    superficial_velocity: float
    cells_per_side: int
    cells_per_d: float
    steps: int
    wall_s: float
    converged: bool


def array_geometry(solid_fraction: float, cells_per_d: float) -> tuple[int, float]:
    """(cells per side n, diameter d in units of L) for an exact solid fraction."""
    diameter = (6.0 * solid_fraction / math.pi) ** (1.0 / 3.0)
    return max(4, round(cells_per_d / diameter)), diameter


OFFSET_DIRECTION = np.array([1.0, 0.7, 0.3])
"""Direction of the sphere's displacement off the cell centre (``array_model``'s ``offset``):
oblique, so that the node rows of all three axes cross the surface at new places."""


def array_model(solid_fraction: float, cells_per_d: float, params: CouplingParameters,
                offset: float = 0.0):
    """The coupled model of the module docstring at rest; the sphere sits ``offset`` Δx along
    ``OFFSET_DIRECTION`` off the centre of the cell (0: centred on a cell corner's node)."""
    n, diameter = array_geometry(solid_fraction, cells_per_d)
    grid = Grid((n, n, n), 1.0 / n, (True, True, True))
    centre = 0.5 + offset / n * OFFSET_DIRECTION
    return coupled_model(grid, 1.0, params, [diameter], centre[None, :], ["fixed"],
                         body_force=(1.0, 0.0, 0.0))


def drag_coefficient(solid_fraction: float, cells_per_d: float, params: CouplingParameters,
                     viscous_number: float = 0.5, tolerance: float = 1e-4,
                     max_time: float = 2.0, offset: float = 0.0) -> DragResult:
    """Run the array to steady state (U and F each changing by at most ``tolerance``, relative,
    per check of every 0.01 L²/ν) and return K = F/(6π η a U) (module docstring); ``offset`` as
    in ``array_model``. Both are watched because either can pass an extremum on the way (the
    converged forcing's U overshoots while its force still creeps), and one check with a small
    change there is not a steady state."""
    model = array_model(solid_fraction, cells_per_d, params, offset)
    n = model.fluid.grid.cells[0]
    steps, converged, wall = run_until_steady(
        model, viscous_number / n**2,
        lambda m: (superficial_velocity(m), float(m.loads.force[0, 0])), tolerance, max_time)
    diameter = float(model.dem.particles.diameter[0])
    return DragResult(drag_of(model), float(model.loads.force[0, 0]), superficial_velocity(model),
                      n, diameter * n, steps, wall, converged)


def run_until_steady(model, dt: float, watched: Callable[[Any], tuple[float, ...]],
                     tolerance: float, max_time: float) -> tuple[int, bool, float]:
    """Step ``model`` by ``dt`` until every value of ``watched(model)`` changes by at most
    ``tolerance`` (relative) per check, a check every ``CHECK_INTERVAL`` L²/ν, or until
    ``max_time``; (steps, steady, wall seconds)."""
    check_every = check_steps(dt, CHECK_INTERVAL)
    monitors: list[SteadyMonitor] | None = None
    start = time.perf_counter()
    steps = 0
    while steps * dt < max_time:
        for _ in range(check_every):
            model.time_step(dt)
        steps += check_every
        values = watched(model)
        if monitors is None:
            monitors = [SteadyMonitor(tolerance / (check_every * dt)) for _ in values]
        if all([m.steady(steps * dt, v) for m, v in zip(monitors, values, strict=True)]):
            return steps, True, time.perf_counter() - start
    return steps, False, time.perf_counter() - start


def superficial_velocity(model) -> float:
    """L⁻³ ∫ (1 − α) u dv over the u nodes."""
    inner = model.fluid.grid.interior_slices(0)
    alpha = model.ibm.alpha[0][inner]
    return float(np.mean((1.0 - alpha) * model.fluid.velocity[0][inner]))


def drag_of(model) -> float:
    """K = F/(6π η a U) of the array now (η = 1); nan at rest (U = 0, the first row)."""
    a = 0.5 * float(model.dem.particles.diameter[0])
    velocity = superficial_velocity(model)
    return float(model.loads.force[0, 0]) / (6.0 * math.pi * a * velocity) if velocity else math.nan


def build(config: Config):
    arr = config["array"]
    model = array_model(arr["solid_fraction"], arr["cells_per_d"], coupling_parameters(config["ibm"]))
    simulation = viscous_step_simulation(config, model, arr["viscous_number"] / model.fluid.grid.cells[0] ** 2)
    d_over_dx = float(model.dem.particles.diameter[0]) / model.fluid.grid.dx

    def summary(sim, output, monitor) -> str:
        return (f"K = {drag_of(sim.model):.5g} at t = {sim.model.time:.4g} L²/ν "
                f"(phi = {arr['solid_fraction']:g}, d/Δx = {d_over_dx:.3g}); "
                f"{steady_note(monitor, 'L²/ν')}")

    attach_scene_output(
        simulation, config,
        {"force": lambda m: float(m.loads.force[0, 0]), "superficial_velocity": superficial_velocity,
         "K": drag_of},
        summary, steady=(superficial_velocity, CHECK_INTERVAL))
    return simulation


def derive(config: Config) -> dict[str, float]:
    arr = config["array"]
    n, diameter = array_geometry(arr["solid_fraction"], arr["cells_per_d"])
    return {"cells_per_side": float(n), "d": diameter, "d_over_dx": diameter * n,
            "dt": arr["viscous_number"] / n**2}


register_kind(SceneKind(
    "periodic_array", __doc__.split("\n")[0], (STEADY_RUN_SECTION, ARRAY, IBM_SECTION), build=build,
    derive=derive,
    derived_doc={"cells_per_side": "n: cells per side of the periodic cell",
                 "d": "d/L: sphere diameter", "d_over_dx": "d/Δx: spheres' resolution",
                 "dt": "Δt ν/L²: time step"},
))
