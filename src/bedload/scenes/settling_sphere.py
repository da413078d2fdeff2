"""Scene kind ``settling_sphere``: a sphere settling from rest onto the bottom of a container.

Units: the sphere diameter d, the velocity scale u_inf (the settling velocity in an unbounded
fluid that defines Re) and ρ_f: ν = 1/Re, g = g* d/u_inf² (pointing to −y), r = ρ_p/ρ_f.
``case`` picks one of the four experiments of ten Cate et al. (2002) (Phys. Fluids 14, 4012;
bedload/data/reference/ten_cate_2002_cases.csv): container 100 × 160 × 100 mm with no-slip
walls (rounded to whole cells), d = 15 mm, ρ_p = 1120 kg/m³, centre 127.5 mm above the bottom;
``case = "custom"`` uses ``density_ratio``, ``reynolds``, ``gravity`` and ``box`` instead, with
walls on all sides or (``periodic_sides``) periodic in x and z. The sphere bounces on the DEM's
bottom wall with the [contact] law. Measured: the velocity history and its maximum.

``bedload run``: the run file's series are the settling velocity −u_y (``velocity``, u_inf) and
the centre height (``height``, d); the summary line gives the largest velocity and its time.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from bedload.coupling import CouplingParameters
from bedload.data import REFERENCE_DIR
from bedload.dem.contacts import ContactLaw
from bedload.errors import ConfigError, SimulationBlowup
from bedload.grid import Grid
from bedload.scenes import SceneKind, register_kind
from bedload.scenes._common import RUN_SECTION, coupling_parameters
from bedload.scenes._ibm_common import (
    IBM_SECTION,
    attach_scene_output,
    coupled_model,
)
from bedload.schema import Key, Section
from bedload.simulation import COLLAPSED_DT_FRACTION, Simulation

if TYPE_CHECKING:
    from bedload.config import Config

TEN_CATE = REFERENCE_DIR / "ten_cate_2002_cases.csv"
DIAMETER_MM, RHO_P, BOX_MM, START_MM, G = 15.0, 1120.0, (100.0, 160.0, 100.0), 127.5, 9.81

SETTLING = Section(
    "settling",
    (
        Key("case", str, "E1", "", "ten Cate et al. (2002) experiment, or custom",
            choices=("E1", "E2", "E3", "E4", "custom")),
        Key("cells_per_d", int, 10, "", "d/Δx", low=2),
        Key("density_ratio", float, 1.16, "", "r = ρ_p/ρ_f (custom)", low=0, open_low=True),
        Key("reynolds", float, 1.5, "", "Re = u_inf d/ν (custom)", low=0, open_low=True),
        Key("gravity", float, 100.0, "u_inf²/d", "g (custom)", low=0, open_low=True),
        Key("box", float, (6.0, 10.0, 6.0), "d", "container (custom)", low=1.5, length=3),
        Key("start_height", float, 8.5, "d", "initial centre height (custom)", low=0.5),
        Key("periodic_sides", bool, False, "", "periodic in x and z instead of walls (custom)"),
        Key("t_col", float, 0.05, "d/u_inf", "contact duration with the bottom", low=0, open_low=True),
        Key("steps_per_contact", float, 50.0, "", "t_col/Δt_DEM", low=1),
    ),
    doc="A sphere settling in a closed (or laterally periodic) container.",
    required=True,
)


@dataclass(frozen=True)
class SettlingSetup:
    density_ratio: float
    reynolds: float
    gravity: float
    box: tuple[float, float, float]
    start_height: float
    periodic_sides: bool


def ten_cate_case(name: str) -> dict[str, float]:
    rows = [line for line in TEN_CATE.read_text().splitlines() if line and not line.startswith("#")]
    for row in csv.DictReader(rows):
        if row["case"] == name:
            return {k: float(v) for k, v in row.items() if k != "case"}
    raise ConfigError(f"settling.case = {name!r}: not in {TEN_CATE}")


def setup(settling) -> SettlingSetup:
    """The dimensionless set-up of a [settling] section (module docstring)."""
    if settling["case"] == "custom":
        return SettlingSetup(settling["density_ratio"], settling["reynolds"], settling["gravity"],
                             tuple(settling["box"]), settling["start_height"], settling["periodic_sides"])
    row = ten_cate_case(settling["case"])
    d = DIAMETER_MM / 1000.0
    return SettlingSetup(RHO_P / row["rho_f"], row["rho_f"] * row["u_inf"] * d / row["mu_f"],
                         G * d / row["u_inf"] ** 2, tuple(b / DIAMETER_MM for b in BOX_MM),
                         START_MM / DIAMETER_MM, False)


def settling_model(s: SettlingSetup, cells_per_d: int, params: CouplingParameters, law: ContactLaw,
                   steps_per_contact: float, cfl: float = 0.5, refuse_unstable: bool = True):
    cells = tuple(max(4, round(b * cells_per_d)) for b in s.box)
    periodic = (s.periodic_sides, False, s.periodic_sides)
    grid = Grid(cells, 1.0 / cells_per_d, periodic)
    centre = np.array([[0.5 * grid.box[0], s.start_height, 0.5 * grid.box[2]]])
    return coupled_model(grid, 1.0 / s.reynolds, params, [1.0], centre, ["free"],
                         density_ratio=s.density_ratio, gravity=(0.0, -s.gravity, 0.0), law=law,
                         cfl=cfl, walls_y=True, steps_per_contact=steps_per_contact,
                         refuse_unstable=refuse_unstable)


@dataclass(frozen=True)
class SettlingRun:
    """Time, settling velocity (−u_y) and height histories; ``problem`` if the run broke."""

    t: np.ndarray
    velocity: np.ndarray
    height: np.ndarray
    wall_s: float
    problem: str | None

    @property
    def max_velocity(self) -> float:
        return float(np.max(self.velocity)) if self.velocity.size else math.nan


def settling_velocity(model) -> float:
    """−u_y of the sphere (positive downwards)."""
    return -float(model.dem.particles.velocity[0, 1])


def height(model) -> float:
    """Height of the sphere's centre above the bottom (y = 0)."""
    return float(model.dem.particles.position[0, 1])


HISTORY = {"velocity": settling_velocity, "height": height}
"""The series of the settling and bouncing scenes: name -> value of the model now."""


def settle(model, t_end: float, dt_max: float = 0.05) -> SettlingRun:
    """Advance to ``t_end`` recording the history; stops at the first unhealthy state, or when
    the stable step collapses (below ``COLLAPSED_DT_FRACTION`` of the largest step taken, as
    in ``Simulation``)."""
    t, v, y = [0.0], [settling_velocity(model)], [height(model)]
    start = time.perf_counter()
    problem = None
    largest = 0.0
    while model.time < t_end * (1 - 1e-12):
        stable = min(model.stable_dt(), dt_max)
        if not stable >= COLLAPSED_DT_FRACTION * largest:
            problem = f"time step collapsed to {stable:.3g} (largest {largest:.3g}): unstable"
            break
        largest = max(largest, stable)
        dt = min(stable, t_end - model.time)
        try:
            model.time_step(dt)
        except (FloatingPointError, SimulationBlowup) as exc:
            problem = str(exc)
            break
        problem = model.health()
        if problem is None and not np.all(np.isfinite(model.dem.particles.velocity)):
            problem = "particle velocity is not finite"
        if problem is not None:
            break
        t.append(model.time)
        v.append(settling_velocity(model))
        y.append(height(model))
    return SettlingRun(np.array(t), np.array(v), np.array(y), time.perf_counter() - start, problem)


def build(config: Config):
    st = config["settling"]
    law = ContactLaw(restitution=0.97, t_col=st["t_col"])
    model = settling_model(setup(st), st["cells_per_d"], coupling_parameters(config["ibm"]), law,
                           st["steps_per_contact"], config["run"]["cfl"])
    simulation = Simulation(model, config["run"]["t_end"], config["run"]["dt_max"])

    def summary(sim, output, monitor) -> str:
        t, v = np.array(output.history["t"]), np.array(output.history["velocity"])
        peak = int(np.argmax(v))
        return (f"u_max/u_inf = {v[peak]:.4g} at t = {t[peak]:.4g} d/u_inf, height "
                f"{height(sim.model):.4g} d at t = {sim.model.time:.4g} d/u_inf "
                f"(d/Δx = {st['cells_per_d']})")

    attach_scene_output(simulation, config, HISTORY, summary)
    return simulation


def derive(config: Config) -> dict[str, float]:
    s = setup(config["settling"])
    return {"density_ratio": s.density_ratio, "Re": s.reynolds, "g": s.gravity,
            "St": s.density_ratio * s.reynolds / 9.0}


register_kind(SceneKind(
    "settling_sphere", __doc__.split("\n")[0], (RUN_SECTION, SETTLING, IBM_SECTION), build=build,
    derive=derive,
    derived_doc={"density_ratio": "r = ρ_p/ρ_f", "Re": "u_inf d/ν", "g": "g d/u_inf²",
                 "St": "r Re/9"},
))
