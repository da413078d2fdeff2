"""Scene kind ``rotating_sphere``: a sphere rotating at a prescribed rate in quiescent fluid.

A sphere of diameter d = 1 at the centre of a triply periodic cube of side L (in d), rotating
at ω about z, fluid viscosity η (ρ_f = 1), Re = ω a²/ν small. Measured: the steady
hydrodynamic torque against Stokes' 8π η a³ ω. The periodic images add a correction of the
order of the solid fraction φ = π/(6 L³) (0.8 % at L = 4), stated with the records.

``bedload run``: the run file's series are the torque T = −T_z and T/(8π η a³ ω); T is checked
every round(0.05 a²/ν / Δt) steps and with ``[run] steady_tolerance`` > 0 the run stops once it changes by less
than that (relative) per 1/ω, else at ``t_end``. ``rotating_torque`` (the validation case) uses
the same test with its tolerance per check.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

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

SPHERE = Section(
    "sphere",
    (
        Key("box", float, 4.0, "d", "side L of the periodic cube", low=1.5),
        Key("cells_per_d", int, 10, "", "d/Δx", low=2),
        Key("viscosity", float, 1.0, "ρ_f ω d²", "η (Re = ω a²/ν = 0.25/η)", low=0, open_low=True),
        Key("viscous_number", float, 0.5, "", "Δt ν/Δx²", low=0, open_low=True),
    ),
    doc="A sphere rotating at ω = 1 about z in a periodic box.",
    required=True,
)


@dataclass(frozen=True)
class SteadyLoad:
    """A steady load and how it was reached."""

    value: float
    steps: int
    wall_s: float
    converged: bool


def _cube(box: float, cells_per_d: int):
    n = round(box * cells_per_d)
    return Grid((n, n, n), 1.0 / cells_per_d, (True, True, True))


def steady(model, dt: float, measure, check_interval: float, tolerance: float, max_steps: int) -> SteadyLoad:
    """Step ``model`` until ``measure(model)`` changes by less than ``tolerance`` (relative) per
    ``check_interval``; shared by the steady Stokes validation scenes."""
    every = check_steps(dt, check_interval)
    monitor = SteadyMonitor(tolerance / (every * dt))
    start = time.perf_counter()
    steps, value = 0, math.nan
    while steps < max_steps:
        for _ in range(every):
            model.time_step(dt)
        steps += every
        value = float(measure(model))
        if monitor.steady(steps * dt, value):
            return SteadyLoad(value, steps, time.perf_counter() - start, True)
    return SteadyLoad(value, steps, time.perf_counter() - start, False)


def check_interval(viscosity: float) -> float:
    """Time between two steady-state checks: 0.05 a²/ν (d = 1)."""
    return 0.05 * 0.25 / viscosity


def viscous_dt(model, viscous_number: float) -> float:
    """Δt = viscous_number Δx²/ν of ``model``."""
    fluid = model.fluid
    return viscous_number * fluid.grid.dx ** 2 / fluid.viscosity


def rotating_model(box: float, cells_per_d: int, viscosity: float, params: CouplingParameters):
    grid = _cube(box, cells_per_d)
    centre = np.full((1, 3), 0.5 * grid.box[0])
    return coupled_model(grid, viscosity, params, [1.0], centre, ["prescribed"],
                         omega=np.array([[0.0, 0.0, 1.0]]))


def rotating_torque(box: float, cells_per_d: int, params: CouplingParameters, viscosity: float = 1.0,
                    viscous_number: float = 0.5, tolerance: float = 1e-4,
                    max_steps: int = 5000) -> tuple[float, SteadyLoad]:
    """(torque / (8π η a³ ω), how it was reached) of the steady rotating sphere."""
    model = rotating_model(box, cells_per_d, viscosity, params)
    result = steady(model, viscous_dt(model, viscous_number), torque, check_interval(viscosity),
                    tolerance, max_steps)
    return result.value / (8.0 * math.pi * viscosity * 0.125), result


def torque(model) -> float:
    """T = −T_z, the torque the fluid resists the rotation with."""
    return -float(model.loads.torque[0, 2])


def torque_ratio(model) -> float:
    """T/(8π η a³ ω) (ω = 1, a = 1/2)."""
    return torque(model) / (8.0 * math.pi * model.fluid.viscosity * 0.125)


def build(config: Config):
    s = config["sphere"]
    model = rotating_model(s["box"], s["cells_per_d"], s["viscosity"], coupling_parameters(config["ibm"]))
    simulation = viscous_step_simulation(config, model, viscous_dt(model, s["viscous_number"]))

    def summary(sim, output, monitor) -> str:
        return (f"torque/(8 pi eta a^3 omega) = {torque_ratio(sim.model):.5g} at t = "
                f"{sim.model.time:.4g}/ω (d/Δx = {s['cells_per_d']}); {steady_note(monitor, '1/ω')}")

    attach_scene_output(simulation, config, {"torque": torque, "torque_ratio": torque_ratio},
                        summary, steady=(torque, check_interval(s["viscosity"])))
    return simulation


register_kind(SceneKind(
    "rotating_sphere", __doc__.split("\n")[0], (STEADY_RUN_SECTION, SPHERE, IBM_SECTION), build=build,
    derive=lambda c: {"Re": 0.25 / c["sphere"]["viscosity"],
                      "solid_fraction": math.pi / (6 * c["sphere"]["box"] ** 3)},
    derived_doc={"Re": "ω a²/ν", "solid_fraction": "φ of the periodic images"},
))
