"""Scene kind ``periodic_settling``: a free sphere settling in a triply periodic cube.

One free sphere of diameter d, density ratio r, at the centre of a periodic cube of side L
(φ = π d³/(6 L³), the geometry of ``periodic_array``), gravity g along −y. A periodic box has no
bottom to hold the mixture's weight, so the mean pressure gradient that does is imposed as a
uniform upward body force b = (r − 1) g V_p / L³ per unit mass on the whole grid: the fluid
outside the sphere carries it to the sphere through the drag, and the part on the sphere's own
volume reaches it through the forcing, so fluid plus sphere gain no momentum. At steady state
the sphere's reduced weight (r − 1) ρ_f g V_p equals ρ_f b L³, the force per sphere of a fixed
array driven by b; the sphere moving at V_p through the fluid is that array seen from the
sphere. So K = (r − 1) ρ_f g V_p / (6π η a U), U = L⁻³ ∫ (1 − α)(v − V_p) dv the superficial
velocity relative to the sphere, is the array's drag coefficient, and the hindered settling
velocity in the frame of zero volume flux is V_s/K with V_s Stokes' (Hasimoto 1959).

Units: L, ν = η/ρ_f = 1. ``settling_reynolds`` sets V_s d/ν (small: Stokes flow), hence g.
The time step is Δt = σ Δx²/ν (σ = ``viscous_number``). ``bedload run``: the series are K and
the sphere's velocity; with ``[run] steady_tolerance`` > 0 the run stops once U changes by less
than that (relative) per L²/ν. ``hindered_settling`` (the validation case) runs it to steady
state as ``periodic_array.drag_coefficient`` does.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from bedload.coupling import CouplingParameters
from bedload.grid import Grid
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
from bedload.scenes.periodic_array import (
    CHECK_INTERVAL,
    DragResult,
    array_geometry,
    run_until_steady,
)
from bedload.schema import Key, Section

if TYPE_CHECKING:
    from bedload.config import Config

SETTLING = Section(
    "periodic_settling",
    (
        Key("solid_fraction", float, 0.03, "", "φ = π d³/(6 L³)", low=0, open_low=True, high=0.5236),
        Key("cells_per_d", float, 10.0, "", "target d/Δx (the grid rounds L/Δx)", low=2),
        Key("density_ratio", float, 2.0, "", "r = ρ_p/ρ_f", low=1, open_low=True),
        Key("settling_reynolds", float, 0.01, "", "V_s d/ν of Stokes' settling velocity",
            low=0, open_low=True),
        Key("viscous_number", float, 0.5, "", "Δt ν/Δx²", low=0, open_low=True),
    ),
    doc="A free sphere settling in a triply periodic cube, the mixture's weight held by a mean "
        "pressure gradient (Hasimoto 1959).",
    required=True,
)


def settling_model(solid_fraction: float, cells_per_d: float, density_ratio: float,
                   settling_reynolds: float, params: CouplingParameters):
    """The coupled model of the module docstring, fluid and sphere at rest."""
    n, diameter = array_geometry(solid_fraction, cells_per_d)
    grid = Grid((n, n, n), 1.0 / n, (True, True, True))
    stokes_velocity = settling_reynolds / diameter
    g = 18.0 * stokes_velocity / ((density_ratio - 1.0) * diameter**2)
    volume = math.pi * diameter**3 / 6.0
    lift = (density_ratio - 1.0) * g * volume  # b L³ with L = 1
    return coupled_model(grid, 1.0, params, [diameter], np.full((1, 3), 0.5), ["free"],
                         density_ratio=density_ratio, gravity=(0.0, -g, 0.0),
                         body_force=(0.0, lift, 0.0))


def sphere_velocity(model) -> float:
    """V_p, the sphere's vertical velocity (negative: settling)."""
    return float(model.dem.particles.velocity[0, 1])


def relative_superficial_velocity(model) -> float:
    """U = L⁻³ ∫ (1 − α)(v − V_p) dv over the v nodes."""
    inner = model.fluid.grid.interior_slices(1)
    alpha = model.ibm.alpha[1][inner]
    return float(np.mean((1.0 - alpha) * (model.fluid.velocity[1][inner] - sphere_velocity(model))))


def reduced_weight(model) -> float:
    """(r − 1) ρ_f g V_p: the sphere's mass times the DEM's reduced gravity."""
    return -float(model.dem.gravity[1]) * float(model.dem.particles.mass[0])


def drag_of(model) -> float:
    """K = (r − 1) g V_p/(6π η a U) (η = ρ_f = 1, L = 1); nan at rest."""
    a = float(model.dem.particles.radius[0])
    velocity = relative_superficial_velocity(model)
    return reduced_weight(model) / (6.0 * math.pi * a * velocity) if velocity else math.nan


def hindered_settling(solid_fraction: float, cells_per_d: float, params: CouplingParameters,
                      density_ratio: float = 2.0, settling_reynolds: float = 0.01,
                      viscous_number: float = 0.5, tolerance: float = 1e-4,
                      max_time: float = 2.0) -> DragResult:
    """Run to steady state (U and V_p each changing by at most ``tolerance``, relative, per
    check of every 0.01 L²/ν) and return K (module docstring) in ``DragResult``'s layout (its
    ``force`` the sphere's reduced weight, its ``superficial_velocity`` U)."""
    model = settling_model(solid_fraction, cells_per_d, density_ratio, settling_reynolds, params)
    n = model.fluid.grid.cells[0]
    steps, converged, wall = run_until_steady(
        model, viscous_number / n**2,
        lambda m: (relative_superficial_velocity(m), sphere_velocity(m)), tolerance, max_time)
    return DragResult(drag_of(model), reduced_weight(model), relative_superficial_velocity(model),
                      n, float(model.dem.particles.diameter[0]) * n, steps, wall, converged)


def build(config: Config):
    s = config["periodic_settling"]
    model = settling_model(s["solid_fraction"], s["cells_per_d"], s["density_ratio"],
                           s["settling_reynolds"], coupling_parameters(config["ibm"]))
    simulation = viscous_step_simulation(config, model, s["viscous_number"] / model.fluid.grid.cells[0] ** 2)
    d_over_dx = float(model.dem.particles.diameter[0]) / model.fluid.grid.dx

    def summary(sim, output, monitor) -> str:
        return (f"K = {drag_of(sim.model):.5g}, V_p = {sphere_velocity(sim.model):.5g} L ν/L² at "
                f"t = {sim.model.time:.4g} L²/ν (phi = {s['solid_fraction']:g}, d/Δx = "
                f"{d_over_dx:.3g}); {steady_note(monitor, 'L²/ν')}")

    attach_scene_output(
        simulation, config,
        {"K": drag_of, "sphere_velocity": sphere_velocity,
         "superficial_velocity": relative_superficial_velocity},
        summary, steady=(relative_superficial_velocity, CHECK_INTERVAL))
    return simulation


def derive(config: Config) -> dict[str, float]:
    s = config["periodic_settling"]
    n, diameter = array_geometry(s["solid_fraction"], s["cells_per_d"])
    return {"cells_per_side": float(n), "d": diameter, "d_over_dx": diameter * n,
            "dt": s["viscous_number"] / n**2}


register_kind(SceneKind(
    "periodic_settling", __doc__.split("\n")[0], (STEADY_RUN_SECTION, SETTLING, IBM_SECTION),
    build=build, derive=derive,
    derived_doc={"cells_per_side": "n: cells per side of the periodic cube",
                 "d": "d/L: sphere diameter", "d_over_dx": "d/Δx: the sphere's resolution",
                 "dt": "Δt ν/L²: time step"},
))
