"""Scene kind ``shear_sphere``: a torque-free neutrally buoyant sphere in simple shear.

A free sphere of diameter d = 1, density ratio 1, no gravity, midway between two walls
(y = 0, H) moving at ∓Γ̇H/2 (u = Γ̇ (y − H/2)), periodic in x and z with period L; it starts
at rest in the linear profile. By symmetry it stays in place and spins up to its torque-free
rate. Measured at steady state (Stokes, Re = Γ̇ a²/ν small): ω_z against −Γ̇/2 and the
symmetric traceless part of the fluid stresslet, S_xy, against (20/3)π η a³ E_xy =
(10/3)π η a³ Γ̇. Walls and periodic images perturb both by O((a/H)³, φ), stated in the records.
"""

from __future__ import annotations

import math

import numpy as np

from bedload.config import Config, Key, Section
from bedload.coupling import CouplingParameters
from bedload.scenes import SceneKind, register_kind
from bedload.scenes._common import RUN_SECTION
from bedload.scenes._ibm_common import (
    IBM_SECTION,
    coupled_model,
    coupling_parameters,
    viscous_step_simulation,
)
from bedload.scenes.rotating_sphere import SteadyLoad, steady

SHEAR = Section(
    "shear",
    (
        Key("box", float, (4.0, 5.0, 4.0), "d", "L_x, H, L_z", low=1.5, length=3),
        Key("cells_per_d", int, 10, "", "d/Δx", low=2),
        Key("viscosity", float, 1.0, "ρ_f Γ̇ d²", "η (Re = Γ̇ a²/ν = 0.25/η)", low=0, open_low=True),
        Key("viscous_number", float, 0.5, "", "Δt ν/Δx²", low=0, open_low=True),
        Key("tolerance", float, 1e-4, "", "steady when ω and S change less than this per 0.05 a²/ν",
            low=0, open_low=True),
    ),
    doc="Free sphere in the middle of a plane Couette flow (Γ̇ = 1).",
    required=True,
)


def symmetric_traceless(s: np.ndarray) -> np.ndarray:
    sym = 0.5 * (s + s.T)
    return sym - np.trace(sym) / 3.0 * np.eye(3)


def shear_model(box, cells_per_d: int, viscosity: float, params: CouplingParameters):
    from bedload.grid import Grid

    cells = tuple(round(b * cells_per_d) for b in box)
    height = cells[1] / cells_per_d
    wall = 0.5 * height
    walls = ((( 0.0,) * 3, (0.0,) * 3), ((-wall, 0.0, 0.0), (wall, 0.0, 0.0)), ((0.0,) * 3, (0.0,) * 3))
    grid = Grid(cells, 1.0 / cells_per_d, (True, False, True), walls)
    centre = 0.5 * np.array(grid.box)[None, :]
    model = coupled_model(grid, viscosity, params, [1.0], centre, ["free"], density_ratio=1.0)
    model.fluid.set_velocity((lambda x, y, z: y - wall, lambda x, y, z: 0.0 * y, lambda x, y, z: 0.0 * y))
    return model


def shear_response(box, cells_per_d: int, params: CouplingParameters, viscosity: float = 1.0,
                   viscous_number: float = 0.5, tolerance: float = 1e-4,
                   max_steps: int = 5000) -> tuple[float, float, SteadyLoad]:
    """(ω_z/(−Γ̇/2), S_xy/((10/3)π η a³ Γ̇), how it was reached) at steady state."""
    model = shear_model(box, cells_per_d, viscosity, params)
    dx = model.fluid.grid.dx
    dt = viscous_number * dx * dx / viscosity
    reference = 10.0 / 3.0 * math.pi * viscosity * 0.125

    def measure(m):
        # ω and S together: a steady combination that moves when either moves
        return -2.0 * m.dem.particles.omega[0, 2] + symmetric_traceless(m.stresslets()[0])[0, 1] / reference

    result = steady(model, dt, measure, 0.05 * 0.25 / viscosity, tolerance, max_steps)
    omega = -2.0 * model.dem.particles.omega[0, 2]
    stresslet = symmetric_traceless(model.stresslets()[0])[0, 1] / reference
    return float(omega), float(stresslet), result


def build(config: Config):
    s = config["shear"]
    model = shear_model(s["box"], s["cells_per_d"], s["viscosity"], coupling_parameters(config))
    return viscous_step_simulation(config, model, "shear")


register_kind(SceneKind(
    "shear_sphere", __doc__.split("\n")[0], (RUN_SECTION, SHEAR, IBM_SECTION), build=build,
    derive=lambda c: {"Re": 0.25 / c["shear"]["viscosity"]},
    derived_doc={"Re": "Γ̇ a²/ν"},
))
