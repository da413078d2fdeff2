"""Config sections and builders shared by the fluid-only scene kinds.

``[grid]``: ``cells`` and ``box`` (Δx = L/n must be the same along the three axes);
``[fluid]``: density, viscosity, uniform body force and the viscous scheme (``auto`` applies the
cost rule of ``bedload.fluid.stepper``). Each scene kind adds its own section (wall speed,
amplitude...) and chooses the boundary conditions.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from bedload.errors import ConfigError
from bedload.fluid.model import FluidModel
from bedload.fluid.stepper import SCHEMES, choose_scheme, viscous_dt_limit
from bedload.grid import Grid
from bedload.io.fields import cell_fields, field_layout
from bedload.io.output import attach_run_output
from bedload.io.paths import checkpointing
from bedload.scenes import SceneKind
from bedload.scenes._common import RUN_SECTION, apply_thread_count
from bedload.schema import Key, Section
from bedload.simulation import Simulation

if TYPE_CHECKING:
    from bedload.config import Config

GRID_SECTION = Section(
    "grid",
    (
        Key("cells", int, units="", doc="cells along x, y, z", low=1, length=3),
        Key("box", float, units="length", doc="box size Lx, Ly, Lz (Δx = L/n equal on all axes)", low=0, open_low=True, length=3),
    ),
    doc="Uniform staggered (MAC) grid.",
    required=True,
)

FLUID_SECTION = Section(
    "fluid",
    (
        Key("density", float, 1.0, "mass/length³", "fluid density ρ_f", low=0, open_low=True),
        Key("viscosity", float, units="mass/(length·time)", doc="dynamic viscosity η_f", low=0, open_low=True),
        Key("body_force", float, (0.0, 0.0, 0.0), "length/time²", "uniform acceleration (gravity, mean pressure gradient / ρ_f)", length=3),
        Key("viscous", str, "auto", "", "implicit viscous directions: auto (cheapest stable of explicit, y, all), or one of " + ", ".join(SCHEMES), choices=("auto", *SCHEMES)),
    ),
    doc="Incompressible Newtonian fluid.",
    required=True,
)

ZERO3 = (0.0, 0.0, 0.0)


def grid_from_config(config: Config, periodic: Sequence[bool], wall_velocity: Any = None) -> Grid:
    """The ``Grid`` of ``[grid]``, with the scene's periodicity and wall velocities."""
    cells, box = config.grid.cells, config.grid.box
    spacings = [length / n for length, n in zip(box, cells, strict=True)]
    if max(spacings) - min(spacings) > 1e-9 * max(spacings):
        raise ConfigError(
            f"grid: box {list(box)} over cells {list(cells)} gives spacings {spacings}; "
            "the grid must be uniform (Δx = Δy = Δz)"
        )
    return Grid(tuple(cells), spacings[0], tuple(periodic), wall_velocity or ((ZERO3, ZERO3),) * 3)


def check_walled(config: Config, periodic: Sequence[bool]) -> None:
    """Config-time check that walled axes have at least two cells."""
    for a, p in enumerate(periodic):
        if not p and config.grid.cells[a] < 2:
            raise ConfigError(f"grid.cells[{a}] = {config.grid.cells[a]}: a walled axis needs at least 2 cells")


def model_from_config(config: Config, grid: Grid, velocity_scale: float, **extra: Any) -> FluidModel:
    """A ``FluidModel`` from ``[fluid]`` and ``[run]``; ``velocity_scale`` feeds the ``auto`` rule."""
    fluid, run = config.fluid, config.run
    threads = apply_thread_count(run)
    nu = fluid.viscosity / fluid.density
    scheme = fluid.viscous
    if scheme == "auto":
        scheme = choose_scheme(grid, nu, velocity_scale, run.cfl, run.dt_max)
    return FluidModel(
        grid, fluid.viscosity, fluid.density, scheme=scheme, cfl=run.cfl, dt_max=run.dt_max,
        body_force=fluid.body_force, workers=threads, **extra,
    )


def fluid_derived(config: Config, grid: Grid, velocity_scale: float, length_scale: float) -> dict[str, float]:
    """Derived numbers every fluid scene reports: Re, viscous time, spacing, Δt limits."""
    fluid, run = config.fluid, config.run
    nu = fluid.viscosity / fluid.density
    scheme = fluid.viscous if fluid.viscous != "auto" else choose_scheme(grid, nu, velocity_scale, run.cfl, run.dt_max)
    dt_adv = run.cfl * grid.dx / velocity_scale if velocity_scale > 0 else math.inf
    dt = min(run.dt_max, dt_adv, viscous_dt_limit(scheme, nu, grid.dx))
    return {
        "reynolds": velocity_scale * length_scale / nu,
        "viscous_time": length_scale**2 / nu,
        "dx": grid.dx,
        "dt_estimate": dt,
        "steps_estimate": run.t_end / dt,
        "viscous_scheme": float(SCHEMES.index(scheme)),
    }


FLUID_DERIVED_DOC = {
    "reynolds": "velocity scale × length scale / ν",
    "viscous_time": "length scale² / ν",
    "dx": "grid spacing",
    "dt_estimate": "time step the scene will take (CFL, viscous limit, dt_max)",
    "steps_estimate": "t_end / dt_estimate",
    "viscous_scheme": "0 explicit, 1 Crank–Nicolson in y, 2 Crank–Nicolson in all directions",
}


SERIES = ("kinetic_energy", "max_divergence", "cfl", "dt", "max_speed")
PLANES = {"eps": (), "eps_u": (3,), "eps_uu": (3, 3), "eps_p": (), "eps_tau": (3, 3)}


class FluidOutput:
    """What ``bedload.io.output.attach_run_output`` writes for a fluid scene (docs/hdf5.md): the
    diagnostics as ``/series``, the x–z plane means ``planes/*`` (fluid only: ``eps`` = 1) per
    snapshot and, with ``[run] fields_interval``, the 3-D velocity and pressure
    (``bedload.io.fields``)."""

    SERIES = SERIES

    def __init__(self, model: FluidModel):
        self.model = model

    def diagnostics(self) -> dict[str, float]:
        return self.model.diagnostics()

    def snapshot_layout(self) -> tuple[dict[str, Any], dict[str, Any]]:
        ny = self.model.grid.cells[1]
        return {f"planes/{n}": ((ny, *shape), "f8") for n, shape in PLANES.items()}, {}

    def static(self) -> dict[str, Any]:
        grid = self.model.grid
        return {"planes/y": grid.coordinates(None, 1)[1 : grid.cells[1] + 1]}

    def snapshot(self) -> dict[str, Any]:
        planes = self.model.plane_means()
        return {f"planes/{n}": planes[n] for n in PLANES}

    def field_layout(self) -> dict[str, Any]:
        return field_layout(self.model.grid, with_alpha=False)

    def fields(self) -> dict[str, Any]:
        model = self.model
        return cell_fields(model.grid, model.velocity, model.density * model.pressure)


def simulation_for(config: Config, model: FluidModel) -> Simulation:
    """The ``Simulation`` running ``model`` to ``run.t_end``, writing ``run.output`` through
    ``bedload.io.output.attach_run_output`` (series every step or every ``run.series_interval``,
    plane-mean snapshots every ``run.snapshot_interval`` and at the end, 3-D fields every
    ``run.fields_interval``) and checkpoints every ``run.checkpoint_interval`` (if > 0)."""
    grid, fluid = model.grid, config.fluid
    sim = Simulation(model, config.run.t_end, config.run.dt_max, **checkpointing(config))
    attach_run_output(
        sim, FluidOutput(model), config,
        scales={"rho_f": fluid.density, "eta_f": fluid.viscosity, "g": tuple(fluid.body_force)},
        geometry={"box": grid.box, "dx": grid.dx, "periodic": grid.periodic, "ny": grid.cells[1],
                  "wall_velocity_top": grid.wall_velocity[1][1]},
    )
    return sim


def fluid_kind(
    name: str,
    doc: str,
    periodic: tuple[bool, bool, bool],
    sections: tuple[Section, ...] = (),
    *,
    walls: Callable[[Config], Any] = lambda config: None,
    initial: Callable[[Config, Grid], Sequence[Callable[..., Any]] | None] = lambda config, grid: None,
    velocity_scale: Callable[[Config], float],
    length_scale: Callable[[Config], float],
) -> SceneKind:
    """A fluid-only ``SceneKind``: [grid], [fluid], [run] plus ``sections``; the boundary
    conditions ``periodic``/``walls(config)``; ``initial(config, grid)`` the initial velocity
    (three functions of x, y, z; ``None`` = rest); the scales feed the ``auto`` rule and
    ``bedload info``."""

    def grid_of(config: Config) -> Grid:
        return grid_from_config(config, periodic, walls(config))

    def check(config: Config) -> None:
        check_walled(config, periodic)
        grid_of(config)

    def derive(config: Config) -> dict[str, float]:
        return fluid_derived(config, grid_of(config), velocity_scale(config), length_scale(config))

    def build(config: Config) -> Simulation:
        grid = grid_of(config)
        model = model_from_config(config, grid, velocity_scale(config))
        functions = initial(config, grid)
        if functions is not None:
            model.set_velocity(functions)
        return simulation_for(config, model)

    return SceneKind(
        name, doc, (GRID_SECTION, FLUID_SECTION, *sections, RUN_SECTION), build, check, derive,
        FLUID_DERIVED_DOC,
    )
