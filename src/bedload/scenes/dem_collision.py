"""Scene kind ``dem_collision``: one binary collision, grain-grain or grain-wall, at any
incidence (the set-ups of the DEM verification cases, ``bedload.dem.setups``).

The run file's series hold the kinetic energies and the overlap; the snapshots the grains
before and after. Units: d, rho_f, and time t_col-independent: sqrt(d/g) with g = 1 (no
gravity acts in this scene unless [collision] gravity > 0).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from bedload.dem import setups
from bedload.dem.model import DemModel
from bedload.io.output import attach_run_output
from bedload.io.paths import checkpointing
from bedload.scenes import SceneKind, register_kind
from bedload.scenes._common import RUN_SECTION, apply_thread_count
from bedload.scenes._dem import CONTACT_DERIVED_DOC, CONTACT_SECTION, contact_derived, contact_law
from bedload.schema import Key, Section
from bedload.simulation import Simulation

if TYPE_CHECKING:
    from bedload.config import Config

COLLISION = Section(
    "collision",
    (
        Key("target", str, "grain", "", "what grain 1 hits", choices=("grain", "wall")),
        Key("d1", float, 1.0, "d", "diameter of the moving grain", low=0, open_low=True),
        Key("d2", float, 1.0, "d", "diameter of the grain at rest (target = grain)", low=0, open_low=True),
        Key("speed", float, 1.0, "sqrt(g d)", "impact speed", low=0, open_low=True),
        Key("angle_deg", float, 0.0, "deg", "incidence angle from the normal", low=0, high=90, open_high=True),
        Key("density_ratio", float, 2.5, "", "grain / fluid density r", low=0, open_low=True),
        Key("gravity", float, 0.0, "g", "gravity along −y (toward the wall), in units of g; "
            "0: none", low=0),
        Key("slope_deg", float, 0.0, "deg", "tilt of gravity toward +x (a wall inclined by this "
            "angle: a grain on a slope)", low=0, high=90, open_high=True),
    ),
    doc="The colliding pair.",
    required=True,
)


def _build(config: Config) -> Simulation:
    c, run = config["collision"], config["run"]
    apply_thread_count(run)
    law = contact_law(config)
    spc = config["contact"]["steps_per_contact"]
    if c["target"] == "wall":
        angle = math.radians(c["angle_deg"])
        system = setups.grain_wall(c["d1"], c["speed"] * math.cos(angle), law, c["density_ratio"],
                                   tangential_speed=c["speed"] * math.sin(angle),
                                   steps_per_contact=spc)
    else:
        system = setups.grain_grain(c["d1"], c["d2"], c["speed"], law, c["density_ratio"],
                                    angle_deg=c["angle_deg"], steps_per_contact=spc)
    slope = math.radians(c["slope_deg"])
    gravity = (c["gravity"] * math.sin(slope), -c["gravity"] * math.cos(slope), 0.0)
    system.gravity[:] = gravity
    model = DemModel(system)
    simulation = Simulation(model, stop_time=run["t_end"], dt_max=run["dt_max"],
                            **checkpointing(config))
    scales = {"rho_f": 1.0, "eta_f": 0.0, "density_ratio": c["density_ratio"], "d": 1.0,
              "g": list(gravity)}
    geometry = {"box": [0.0, 0.0, 0.0], "dx": 0.0, "periodic": [False, False, False],
                "wall_velocity_top": [0.0, 0.0, 0.0], "ny": 0}
    attach_run_output(simulation, model, config, scales, geometry)
    return simulation


register_kind(SceneKind(
    name="dem_collision",
    doc="one binary collision, grain-grain or grain-wall, at any incidence (DEM only)",
    sections=(RUN_SECTION, COLLISION, CONTACT_SECTION),
    build=_build,
    derive=contact_derived,
    derived_doc=CONTACT_DERIVED_DOC,
))
