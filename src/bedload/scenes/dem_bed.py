"""Scene kind ``dem_bed``: settle a dry bed of grains on a rough wall (paper Sec. II C, first
initialisation step) and save it to a run file.

N grains (5 % diameter dispersion) start in a random loose state in a periodic Lx x Lz column
above a rough wall of fixed half-grains and fall under gravity until a kinetic-energy
criterion and a static-equilibrium (net force) criterion say the bed is at rest, a
preparation-only velocity damping being switched on in between (``bedload.dem.packing.
rest_check``, the protocol of ``packing.settle``); the run then stops and its last snapshot is
the settled bed. Each model step ([run] dt_max) is a block of DEM steps and the rest criterion
is checked between blocks. Units: d, rho_f, sqrt(d/g).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from bedload.dem import packing
from bedload.dem.model import DemModel
from bedload.errors import ConfigError
from bedload.io.output import attach_run_output
from bedload.io.paths import checkpointing
from bedload.scenes import SceneKind, register_kind
from bedload.scenes._common import RUN_SECTION, apply_thread_count
from bedload.scenes._dem import CONTACT_DERIVED_DOC, CONTACT_SECTION, contact_derived, contact_law
from bedload.schema import Key, Section
from bedload.simulation import Schedule, Simulation

if TYPE_CHECKING:
    from bedload.config import Config

GRAINS = Section(
    "grains",
    (
        Key("count", int, 170, "", "number of free grains (paper: 170)", low=1),
        Key("dispersion", float, 0.05, "", "half-width of the uniform diameter distribution / d", low=0, high=0.5),
        Key("density_ratio", float, 2.5, "", "grain / fluid density r (paper: 2.5)", low=0, open_low=True),
        Key("loose_fraction", float, 0.25, "", "solid fraction of the initial random loose column", low=0.01, high=0.35),
    ),
    doc="The grains and their initial loose state.",
    required=True,
)
BOX = Section(
    "box",
    (
        Key("lx", float, 4.0, "d", "streamwise period (paper: 4 d)", low=0, open_low=True),
        Key("lz", float, 4.0, "d", "spanwise period (paper: 4 d)", low=0, open_low=True),
    ),
    doc="Horizontal periods of the box (y is vertical, the rough wall at y = 0).",
)
SETTLE = Section(
    "settle",
    (
        Key("threshold", float, 1e-6, "m g d", "rest when the kinetic energy per grain is below this", low=0, open_low=True),
        Key("force_tolerance", float, 1e-3, "m g", "and the largest net force (contacts + weight) on a grain is below this fraction of its weight (0: no force criterion)", low=0),
        Key("damping", float, 10.0, "sqrt(g/d)", "velocity damping rate switched on once the energy criterion holds, until the force criterion does (preparation only)", low=0),
    ),
    doc="Rest criterion of the settling (kinetic energy, then static equilibrium) and the "
        "preparation-only damping that reaches it (docs/dem.md).",
)


def _check(config: Config) -> None:
    cut = 1.0 + config["grains"]["dispersion"] + config["contact"]["skin"]
    for name in ("lx", "lz"):
        if config["box"][name] < 2.0 * cut:
            raise ConfigError(f"box.{name} = {config['box'][name]:g}: must be at least "
                              f"{2 * cut:g} d (twice the largest diameter plus skin)")


def _derive(config: Config) -> dict[str, float]:
    g = config["grains"]
    return {**contact_derived(config), "density_ratio": g["density_ratio"],
            "grains": float(g["count"])}


def _build(config: Config) -> Simulation:
    run, grains, box = config["run"], config["grains"], config["box"]
    apply_thread_count(run)
    law = contact_law(config)
    system = packing.loose_bed(
        grains["count"], box["lx"], box["lz"], law, grains["density_ratio"],
        np.random.default_rng(run["seed"]), width=grains["dispersion"],
        solid_fraction=grains["loose_fraction"],
        steps_per_contact=config["contact"]["steps_per_contact"], skin=config["contact"]["skin"],
    )
    model = DemModel(system)
    simulation = Simulation(model, stop_time=run["t_end"], dt_max=run["dt_max"],
                            **checkpointing(config))
    fall = math.sqrt(2.0 * float(system.particles.position[:, 1].max()))
    rest = config["settle"]

    def settled(sim: Simulation) -> None:
        if sim.model.time >= fall and packing.rest_check(
                system, 1.0, rest["threshold"], rest["force_tolerance"], rest["damping"]):
            sim.stop_time = sim.model.time

    def report(sim: Simulation) -> None:
        phi, height = packing.bed_summary(system)
        forces = packing.net_force_ratios(system)
        state = "at rest" if sim.stop_time < run["t_end"] else "NOT at rest (t_end reached)"
        print(f"dem_bed: {state} at t = {sim.model.time:.4g} sqrt(d/g): bulk solid fraction "
              f"{phi:.4f}, equivalent bed height {height:.3f} d, net grain force max "
              f"{forces.max():.3g} median {np.median(forces):.3g} m g; saved to {run['output']}")

    simulation.add_callback("settled", Schedule(every=1), settled)
    scales = {"rho_f": 1.0, "eta_f": 0.0, "density_ratio": grains["density_ratio"], "d": 1.0,
              "g": [0.0, -1.0, 0.0]}
    geometry = {"box": [box["lx"], float(system.particles.position[:, 1].max()) + 1.0, box["lz"]],
                "dx": 0.0, "periodic": [True, False, True], "wall_velocity_top": [0.0, 0.0, 0.0],
                "ny": 0}
    attach_run_output(simulation, model, config, scales, geometry, on_finish=report)
    return simulation


register_kind(SceneKind(
    name="dem_bed",
    doc="settle a dry bed of grains on a rough wall of fixed half-grains (DEM only)",
    sections=(RUN_SECTION, GRAINS, BOX, CONTACT_SECTION, SETTLE),
    build=_build,
    check=_check,
    derive=_derive,
    derived_doc={**CONTACT_DERIVED_DOC, "density_ratio": "r = rho_p / rho_f",
                 "grains": "number of free grains"},
))
