"""Pieces shared by the IBM validation scenes: the [ibm] section and a one-call model builder."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from bedload.config import Config, Key, Section
from bedload.coupling import VIRTUAL_MASS_COEFFICIENT, CoupledModel, CouplingParameters, reduced_gravity
from bedload.dem.contacts import ContactLaw
from bedload.dem.particles import KINDS, Particles
from bedload.dem.system import DemSystem
from bedload.dem.walls import FlatWall
from bedload.fluid.model import FluidModel
from bedload.grid import Grid

IBM_SECTION = Section(
    "ibm",
    (
        Key("transition_width", float, 1.3, "Δx", "width Δ_α of the α_IBM transition", low=0, open_low=True),
        Key("forcing_subloops", int, 2, "", "forcing/Crank-Nicolson subloops per RK substep", low=1),
        Key("lubrication", bool, False, "", "normal lubrication force of Appendix D (eq. D1)"),
        Key("radius_shift", float, 0.0, "Δx", "optional hydrodynamic-radius correction of the α profile (0 = the paper's method)"),
        Key("virtual_mass", float, VIRTUAL_MASS_COEFFICIENT, "",
            "C_v of the virtual-mass stabilisation (docs/coupling.md; 0 = the paper's explicit coupling)", low=0),
        Key("subloop_projection", bool, False, "", "end each forcing subloop but the last with "
            "a projection (docs/coupling.md \"Stability\"; false = the paper's subloop)"),
    ),
    doc="Immersed boundary (Sec. II A) and the optional lubrication of Appendix D.",
)


def coupling_parameters(config: Config) -> CouplingParameters:
    ibm = config["ibm"]
    return CouplingParameters(
        radius_shift=ibm["radius_shift"],
        thickness=ibm["transition_width"], forcing_subloops=ibm["forcing_subloops"],
        lubrication=ibm["lubrication"], virtual_mass=ibm["virtual_mass"],
        subloop_projection=ibm["subloop_projection"],
    )


def coupled_model(
    grid: Grid,
    viscosity: float,
    params: CouplingParameters,
    diameters: Sequence[float],
    positions: np.ndarray,
    kinds: Sequence[str],
    density_ratio: float = 1.0,
    gravity: tuple[float, float, float] = (0.0, 0.0, 0.0),
    body_force: tuple[float, float, float] = (0.0, 0.0, 0.0),
    law: ContactLaw | None = None,
    cfl: float = 0.5,
    dt_max: float = np.inf,
    velocity: np.ndarray | None = None,
    omega: np.ndarray | None = None,
    walls_y: bool = False,
    steps_per_contact: float = 50.0,
    refuse_unstable: bool = True,
) -> CoupledModel:
    """A ``CoupledModel`` of spheres (fluid density 1) on ``grid``.

    ``kinds``: "free", "fixed" or "prescribed" per sphere (prescribed: constant ``velocity`` and
    ``omega``). ``walls_y``: DEM walls at y = 0 and y = L_y (the fluid's y walls). A periodic
    axis shorter than the DEM's list cut-off allows is left non-periodic in the DEM (one sphere
    in a small cell has no contacts across it).
    """
    fluid = FluidModel(grid, viscosity, 1.0, scheme="all", cfl=cfl, dt_max=dt_max, body_force=body_force)
    particles = Particles(np.asarray(diameters, float), np.asarray(positions, float), density_ratio,
                          kind=np.array([KINDS[k] for k in kinds], dtype=np.int8))
    if velocity is not None:
        particles.velocity[:] = velocity
    if omega is not None:
        particles.omega[:] = omega
    walls = (FlatWall(0.0, "bottom"), FlatWall(grid.box[1], "top")) if walls_y else ()
    period = [grid.box[a] if grid.periodic[a] and grid.box[a] >= 2.4 * max(diameters) else 0.0 for a in (0, 2)]
    dem = DemSystem(particles, law or ContactLaw(), reduced_gravity(gravity, density_ratio),
                    period_x=period[0], period_z=period[1], walls=walls,
                    steps_per_contact=steps_per_contact)
    return CoupledModel(fluid, dem, params, gravity=gravity,
                        hydrostatic_reference=(0.0, grid.box[1], 0.0), refuse_unstable=refuse_unstable)


def viscous_step_simulation(config: Config, model: CoupledModel, section: str) -> Any:
    """A ``Simulation`` of ``model`` at the fixed viscous step Δt = viscous_number Δx²/ν of
    ``[section]`` (keys ``viscous_number``, ``cells_per_d``, ``viscosity``), capped by dt_max."""
    from bedload.simulation import Simulation

    s, run = config[section], config["run"]
    dt = s["viscous_number"] / (s["cells_per_d"] ** 2 * s["viscosity"])
    return Simulation(model, run["t_end"], min(dt, run["dt_max"]))
