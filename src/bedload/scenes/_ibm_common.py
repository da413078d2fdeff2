"""Pieces shared by the IBM validation scenes: the [ibm] section, a one-call model builder, the
steady-state test and the run file each scene writes (its own series and a one-line summary).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from bedload.coupling import (
    VIRTUAL_MASS_COEFFICIENT,
    CoupledModel,
    CouplingParameters,
    reduced_gravity,
)
from bedload.dem.contacts import ContactLaw
from bedload.dem.particles import KINDS, Particles
from bedload.dem.system import DemSystem
from bedload.dem.walls import FlatWall
from bedload.fluid.model import FluidModel
from bedload.grid import Grid
from bedload.io.output import attach_run_output
from bedload.scenes._common import FORCING_KEYS, RUN_SECTION
from bedload.schema import Key, Section
from bedload.simulation import Schedule, Simulation

if TYPE_CHECKING:
    from bedload.config import Config

LOGGER = logging.getLogger("bedload.scenes")

STEADY_RUN_SECTION = Section(
    "run",
    (*RUN_SECTION.keys,
     Key("steady_tolerance", float, 0.0, "1/scene time unit",
         "stop at steady state: when the scene's monitored value changes by less than this "
         "(relative) per unit time between two of its checks (the scene's docstring); "
         "0 = off, run to t_end", low=0)),
    doc=RUN_SECTION.doc,
    required=True,
)
""":data:`bedload.scenes._common.RUN_SECTION` plus the steady-state stop of the scenes whose
goal is a steady state."""

IBM_SECTION = Section(
    "ibm",
    (
        Key("transition_width", float, 1.3, "Δx", "width Δ_α of the α_IBM transition", low=0, open_low=True),
        Key("forcing_subloops", int, 2, "", "forcing/Crank-Nicolson subloops per RK substep", low=1),
        Key("lubrication", bool, False, "", "normal lubrication force of Appendix D (eq. D1)"),
        Key("virtual_mass", float, VIRTUAL_MASS_COEFFICIENT, "",
            "C_v of the virtual-mass stabilisation (docs/coupling.md; 0 = the paper's explicit coupling)", low=0),
        Key("subloop_projection", bool, False, "", "end each forcing subloop but the last with "
            "a projection (docs/coupling.md \"Stability\"; false = the paper's subloop)"),
        *FORCING_KEYS,
    ),
    doc="Immersed boundary (Sec. II A) and the optional lubrication of Appendix D.",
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


def viscous_step_simulation(config: Config, model: CoupledModel, dt: float) -> Any:
    """A ``Simulation`` of ``model`` at the fixed step ``dt`` (capped by dt_max) that ends on
    the first whole step at or after t_end: a steady load depends on Δt, so a shortened last
    step would change the value the run ends with (docs/decisions.md)."""
    run = config["run"]
    dt = min(dt, run["dt_max"])
    steps = math.ceil(run["t_end"] / dt * (1 - 1e-9))
    return Simulation(model, steps * dt, dt)


def check_steps(dt: float, interval: float) -> int:
    """Steps of ``dt`` between two steady-state checks about ``interval`` apart (at least 1)."""
    return max(1, round(interval / dt))


@dataclass
class SteadyMonitor:
    """Relative change of a monitored value per unit time between two checks; steady once it is
    at most ``tolerance`` (shared by the scenes' ``steady_tolerance`` stop and the validation
    runs)."""

    tolerance: float
    time: float = math.nan
    value: float = math.nan
    rate: float = math.inf
    """Relative change per unit time at the last check (inf before the second)."""

    def steady(self, time: float, value: float) -> bool:
        """Record a check of ``value`` at ``time``; True when steady."""
        change, elapsed = abs(value - self.value), time - self.time
        steady = change <= self.tolerance * abs(value) * elapsed  # False while nan (first check)
        if elapsed > 0:
            self.rate = change / (abs(value) * elapsed) if value != 0 else math.inf
        self.time, self.value = time, value
        return steady


Measure = Callable[[CoupledModel], float]


class SceneOutput:
    """What ``bedload.io.output.attach_run_output`` writes for an IBM scene: the coupled model's
    snapshots (grains, contacts, plane means; docs/hdf5.md) and the scene's own series
    (``series``: name -> value of the model now), also kept in ``history`` for the summary."""

    def __init__(self, model: CoupledModel, series: Mapping[str, Measure]):
        self.model = model
        self._series = dict(series)
        self.SERIES = ("dt", *self._series)
        self.history: dict[str, list[float]] = {name: [] for name in ("t", *self.SERIES)}

    def diagnostics(self) -> dict[str, float]:
        values = {"dt": self.model.fluid.last_dt,
                  **{name: float(f(self.model)) for name, f in self._series.items()}}
        for name, value in (("t", self.model.time), *values.items()):
            self.history[name].append(value)
        return values

    def snapshot_layout(self) -> tuple[dict[str, Any], dict[str, Any]]:
        return self.model.snapshot_layout()

    def static(self) -> dict[str, np.ndarray]:
        return self.model.static()

    def snapshot(self) -> dict[str, np.ndarray]:
        return self.model.snapshot()

    def field_layout(self) -> dict[str, Any]:
        return self.model.field_layout()

    def fields(self) -> dict[str, np.ndarray]:
        return self.model.fields()


def attach_scene_output(simulation: Any, config: Config, series: Mapping[str, Measure],
                        summary: Callable[[Any, SceneOutput, SteadyMonitor | None], str],
                        steady: tuple[Measure, float] | None = None) -> SceneOutput:
    """Write ``[run] output`` for the IBM scene run by ``simulation``: ``series`` every
    ``series_interval`` (0: every step), snapshots of the coupled model every
    ``snapshot_interval`` and at the end, and the line ``summary(simulation, output,
    monitor)`` logged at the end. ``steady`` = (monitored value, check interval): with
    ``[run] steady_tolerance`` > 0 the run stops at the first check at which the value
    changed by less than that per unit time since the previous check; checks are
    ``check_steps`` fixed steps apart, as in the validation runs."""
    model: CoupledModel = simulation.model
    run = config["run"]
    monitor = None
    if steady is not None and run.get("steady_tolerance", 0.0) > 0:
        measure, interval = steady
        interval = check_steps(simulation.dt_max, interval) * simulation.dt_max
        monitor = SteadyMonitor(run["steady_tolerance"])

        def check(sim: Any) -> None:
            if monitor.steady(sim.model.time, float(measure(sim.model))):
                sim.stop_time = sim.model.time

        # before the output's own callbacks: a stop found now still gets the final snapshot
        simulation.add_callback("steady", Schedule(interval=interval), check)
    output = SceneOutput(model, series)
    grid, p = model.fluid.grid, model.dem.particles
    ratio = p.mass / (model.fluid.density * p.volume())
    scales = {"rho_f": model.fluid.density, "eta_f": model.fluid.viscosity * model.fluid.density,
              "density_ratio": float(ratio[0]), "d": float(p.diameter[0]),
              "g": tuple(float(g) for g in model.gravity)}
    geometry = {"box": grid.box, "dx": grid.dx, "periodic": grid.periodic, "ny": grid.cells[1],
                "wall_velocity_top": grid.wall_velocity[1][1]}

    def report(sim: Any) -> None:
        LOGGER.info(f"{config.kind}: {summary(sim, output, monitor)}; run file {run['output']}")

    attach_run_output(simulation, output, config, scales, geometry, on_finish=report)
    return output


def steady_note(monitor: SteadyMonitor | None, unit: str) -> str:
    """How a steady scene ended, for its summary line."""
    if monitor is None:
        return "no steady-state test (run.steady_tolerance = 0)"
    state = "steady" if monitor.rate <= monitor.tolerance else "NOT steady at t_end"
    return (f"{state}: relative change {monitor.rate:.2g} per {unit} "
            f"(steady_tolerance {monitor.tolerance:g})")
