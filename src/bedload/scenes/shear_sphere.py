"""Scene kind ``shear_sphere``: a torque-free neutrally buoyant sphere in simple shear.

A free sphere of diameter d = 1, density ratio 1, no gravity, midway between two walls
(y = 0, H) moving at ∓Γ̇H/2 (u = Γ̇ (y − H/2)), periodic in x and z with period L; it starts
at rest in the linear profile. By symmetry it stays in place and spins up to its torque-free
rate. Measured at steady state (Stokes, Re = Γ̇ a²/ν small): ω_z against −Γ̇/2 and the
symmetric traceless part of the fluid stresslet, S_xy, against (20/3)π η a³ E_xy =
(10/3)π η a³ Γ̇. Walls and periodic images perturb both by O((a/H)³, φ), stated in the records.

``bedload run``: the run file's series are the two ratios (``omega_ratio`` = ω_z/(−Γ̇/2),
``stresslet_ratio``); their sum is checked every round(0.05 a²/ν / Δt) steps and with ``[run] steady_tolerance``
> 0 the run stops once it changes by less than that (relative) per 1/Γ̇, else at ``t_end``.
``shear_response`` (the validation case) uses the same test with its tolerance per check.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from bedload.coupling import CouplingParameters
from bedload.grid import Grid
from bedload.ibm.surface import surface_stresslet
from bedload.scenes import SceneKind, register_kind
from bedload.scenes._common import coupling_parameters
from bedload.scenes._ibm_common import (
    IBM_SECTION,
    STEADY_RUN_SECTION,
    attach_scene_output,
    coupled_model,
    steady_note,
    viscous_step_simulation,
)
from bedload.scenes.rotating_sphere import SteadyLoad, check_interval, steady, viscous_dt
from bedload.schema import Key, Section

if TYPE_CHECKING:
    from bedload.config import Config

SHEAR = Section(
    "shear",
    (
        Key("box", float, (4.0, 5.0, 4.0), "d", "L_x, H, L_z", low=1.5, length=3),
        Key("cells_per_d", int, 10, "", "d/Δx", low=2),
        Key("viscosity", float, 1.0, "ρ_f Γ̇ d²", "η (Re = Γ̇ a²/ν = 0.25/η)", low=0, open_low=True),
        Key("viscous_number", float, 0.5, "", "Δt ν/Δx²", low=0, open_low=True),
    ),
    doc="Free sphere in the middle of a plane Couette flow (Γ̇ = 1).",
    required=True,
)


def symmetric_traceless(s: np.ndarray) -> np.ndarray:
    sym = 0.5 * (s + s.T)
    return sym - np.trace(sym) / 3.0 * np.eye(3)


def shear_model(box, cells_per_d: int, viscosity: float, params: CouplingParameters):
    cells = tuple(round(b * cells_per_d) for b in box)
    height = cells[1] / cells_per_d
    wall = 0.5 * height
    walls = ((( 0.0,) * 3, (0.0,) * 3), ((-wall, 0.0, 0.0), (wall, 0.0, 0.0)), ((0.0,) * 3, (0.0,) * 3))
    grid = Grid(cells, 1.0 / cells_per_d, (True, False, True), walls)
    centre = 0.5 * np.array(grid.box)[None, :]
    model = coupled_model(grid, viscosity, params, [1.0], centre, ["free"], density_ratio=1.0)
    model.fluid.set_velocity((lambda x, y, z: y - wall, lambda x, y, z: 0.0 * y, lambda x, y, z: 0.0 * y))
    return model


def steady_shear_model(box, cells_per_d: int, params: CouplingParameters, viscosity: float = 1.0,
                       viscous_number: float = 0.5, tolerance: float = 1e-4,
                       max_steps: int = 5000) -> tuple[Any, SteadyLoad]:
    """(the model, how it was reached) at steady state (module docstring)."""
    model = shear_model(box, cells_per_d, viscosity, params)
    result = steady(model, viscous_dt(model, viscous_number), monitored, check_interval(viscosity),
                    tolerance, max_steps)
    return model, result


def shear_response(box, cells_per_d: int, params: CouplingParameters, viscosity: float = 1.0,
                   viscous_number: float = 0.5, tolerance: float = 1e-4,
                   max_steps: int = 5000) -> tuple[float, float, SteadyLoad]:
    """(ω_z/(−Γ̇/2), S_xy/((10/3)π η a³ Γ̇), how it was reached) at steady state."""
    model, result = steady_shear_model(box, cells_per_d, params, viscosity, viscous_number,
                                       tolerance, max_steps)
    return omega_ratio(model), stresslet_ratio(model), result


def omega_ratio(model) -> float:
    """ω_z/(−Γ̇/2) (Γ̇ = 1)."""
    return -2.0 * float(model.dem.particles.omega[0, 2])


def stokes_stresslet(model) -> float:
    """(10/3)π η a³ Γ̇ = (20/3)π η a³ E_xy, Stokes' S_xy of the sphere (a = 1/2, Γ̇ = 1)."""
    return 10.0 / 3.0 * math.pi * model.fluid.viscosity * 0.125


def stresslet_ratio(model, inner: str | None = None) -> float:
    """S_xy/((10/3)π η a³ Γ̇) of the symmetric traceless stresslet (a = 1/2), its inner stress
    ``inner`` (``CoupledModel.stresslets``)."""
    return float(symmetric_traceless(model.stresslets(inner)[0])[0, 1]) / stokes_stresslet(model)


def flow_stresslet_ratio(model, cells_outside: float) -> float:
    """S_xy of the flow through the sphere r = a + ``cells_outside`` Δx about the grain
    (``bedload.ibm.surface``, Batchelor 1970) over (10/3)π η a³ Γ̇: the stresslet the simulated
    flow carries, read outside the forcing shell."""
    fluid = model.fluid
    radius = 0.5 + cells_outside * fluid.grid.dx
    s = surface_stresslet(fluid.grid, fluid.velocity, fluid.density * fluid.pressure,
                          fluid.viscosity, model.dem.particles.position[0], radius)
    return float(s[0, 1]) / stokes_stresslet(model)


def monitored(model) -> float:
    # ω and S together: a steady combination that moves when either moves
    return omega_ratio(model) + stresslet_ratio(model)


def build(config: Config):
    s = config["shear"]
    model = shear_model(s["box"], s["cells_per_d"], s["viscosity"], coupling_parameters(config["ibm"]))
    simulation = viscous_step_simulation(config, model, viscous_dt(model, s["viscous_number"]))

    def summary(sim, output, monitor) -> str:
        return (f"omega/(shear/2) = {omega_ratio(sim.model):.5g}, S_xy/((20/3) pi eta a^3 E) = "
                f"{stresslet_ratio(sim.model):.5g} at t = {sim.model.time:.4g}/Γ̇ "
                f"(d/Δx = {s['cells_per_d']}); {steady_note(monitor, '1/Γ̇')}")

    attach_scene_output(simulation, config,
                        {"omega_ratio": omega_ratio, "stresslet_ratio": stresslet_ratio},
                        summary, steady=(monitored, check_interval(s["viscosity"])))
    return simulation


register_kind(SceneKind(
    "shear_sphere", __doc__.split("\n")[0], (STEADY_RUN_SECTION, SHEAR, IBM_SECTION), build=build,
    derive=lambda c: {"Re": 0.25 / c["shear"]["viscosity"]},
    derived_doc={"Re": "Γ̇ a²/ν"},
))
