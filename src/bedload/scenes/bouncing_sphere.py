"""Scene kind ``bouncing_sphere``: an immersed sphere bouncing on a wall (Gondret et al. 2002).

Units d, the impact velocity scale u_in and ρ_f: ν = 1/Re, r = 9 St/Re (St = ρ_p u_in d/(9η),
Re = u_in d/ν). The sphere starts ``start_gap`` d above the bottom wall moving down at u_in, in
a column periodic in x and z; gravity g = 18ν(1 + 0.15 Re^0.687)/(r − 1) (Schiller–Naumann)
keeps u_in its terminal velocity. Contacts: dry restitution ``restitution`` (0.97 in the
experiments), t_col = ``t_col``; the normal lubrication of Appendix D is on, in the paper's form
(``lubrication_cutoff = 0``) or as the resolved-gap correction below δ_c = ``lubrication_cutoff``
Δx (``bedload.dem.lubrication``).
Measured: e_wet = u_r/u_a, u_a the largest approach velocity once the sphere has travelled 1 d
(the launch transient left out) and before the first contact, u_r the largest rebound velocity
after it; St_a = St · u_a/u_in the Stokes number of that impact; the closest approach is the
smallest surface gap to the wall over the run (negative: the contact's overlap).

``bedload run``: the run file's series are the velocity −u_y (``velocity``, u_in) and the centre
height (``height``, d); the summary line gives e_wet, u_a, St_a and the closest approach
measured on that series (``bounce_measures``, as the validation case does on its history).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from bedload.coupling import CouplingParameters
from bedload.dem.contacts import ContactLaw
from bedload.grid import Grid
from bedload.scenes import SceneKind, register_kind
from bedload.scenes._common import LUBRICATION_CUTOFF, RUN_SECTION, coupling_parameters
from bedload.scenes._ibm_common import (
    IBM_SECTION,
    attach_scene_output,
    coupled_model,
)
from bedload.scenes.settling_sphere import HISTORY, settle
from bedload.schema import Key, Section
from bedload.simulation import Simulation

if TYPE_CHECKING:
    from bedload.config import Config

BOUNCE = Section(
    "bounce",
    (
        Key("stokes", float, 27.0, "", "St = ρ_p u_in d/(9η)", low=0, open_low=True),
        Key("reynolds", float, 30.0, "", "Re = u_in d/ν", low=0, open_low=True),
        Key("box", float, (5.0, 8.0, 5.0), "d", "column (periodic in x, z)", low=1.5, length=3),
        Key("start_gap", float, 2.0, "d", "initial gap to the wall", low=1, open_low=True),
        Key("cells_per_d", int, 8, "", "d/Δx", low=2),
        Key("restitution", float, 0.97, "", "dry restitution e_dry", low=0, open_low=True, high=1),
        Key("t_col", float, 0.02, "d/u_in", "contact duration", low=0, open_low=True),
        LUBRICATION_CUTOFF,
    ),
    doc="Immersed sphere bouncing on the bottom wall.",
    required=True,
)


@dataclass(frozen=True)
class Bounce:
    e_wet: float
    approach: float
    stokes_impact: float
    closest_gap: float
    wall_s: float
    problem: str | None


def bouncing_model(stokes: float, reynolds: float, box, start_gap: float, cells_per_d: int,
                   restitution: float, t_col: float, params: CouplingParameters,
                   lubrication_cutoff: float = 0.0):
    """The coupled model of the module docstring (``lubrication_cutoff`` in Δx, 0: eq. D1)."""
    r = 9.0 * stokes / reynolds
    nu = 1.0 / reynolds
    g = 18.0 * nu * (1.0 + 0.15 * reynolds**0.687) / (r - 1.0)
    cells = tuple(round(b * cells_per_d) for b in box)
    grid = Grid(cells, 1.0 / cells_per_d, (True, False, True))
    centre = np.array([[0.5 * grid.box[0], 0.5 + start_gap, 0.5 * grid.box[2]]])
    params = replace(params, lubrication_cutoff=lubrication_cutoff)
    model = coupled_model(grid, nu, params, [1.0], centre, ["free"], density_ratio=r,
                          gravity=(0.0, -g, 0.0), law=ContactLaw(restitution, t_col), walls_y=True,
                          velocity=np.array([[0.0, -1.0, 0.0]]))
    return model


def bounce(stokes: float, reynolds: float, box=(5.0, 8.0, 5.0), start_gap: float = 2.0,
           cells_per_d: int = 8, restitution: float = 0.97, t_col: float = 0.02,
           params: CouplingParameters = CouplingParameters(lubrication=True),
           t_end: float = 4.0, dt_max: float = 0.02, lubrication_cutoff: float = 0.0) -> Bounce:
    """Run one bounce and measure e_wet (module docstring)."""
    model = bouncing_model(stokes, reynolds, box, start_gap, cells_per_d, restitution, t_col, params,
                           lubrication_cutoff)
    run = settle(model, t_end, dt_max=dt_max)
    return bounce_measures(run.velocity, run.height, stokes, run.wall_s, run.problem)


def bounce_measures(down: np.ndarray, height: np.ndarray, stokes: float, wall_s: float = math.nan,
                    problem: str | None = None) -> Bounce:
    """e_wet, u_a, St_a and the closest gap (module docstring) of a history of the velocity
    ``down`` (positive = moving down) and the centre ``height``, starting at the launch."""
    # the first bounce ends the approach: the first recorded step moving up
    rising = np.nonzero(down[1:] < 0.0)[0]
    first = int(rising[0]) + 1 if rising.size else len(down)
    travelled = np.nonzero(height[:first] <= height[0] - 1.0)[0]
    approach = float(np.max(down[travelled])) if travelled.size else math.nan
    rebound = float(np.max(-down[first:])) if first < len(down) else math.nan
    e_wet = rebound / approach if approach > 0 else math.nan
    closest = float(np.min(height)) - 0.5  # d = 1, the wall at y = 0
    return Bounce(e_wet, approach, stokes * approach, closest, wall_s, problem)


def build(config: Config):
    b = config["bounce"]
    model = bouncing_model(b["stokes"], b["reynolds"], b["box"], b["start_gap"], b["cells_per_d"],
                           b["restitution"], b["t_col"], coupling_parameters(config["ibm"]),
                           b["lubrication_cutoff"])
    simulation = Simulation(model, config["run"]["t_end"], config["run"]["dt_max"])

    def summary(sim, output, monitor) -> str:
        m = bounce_measures(np.array(output.history["velocity"]),
                            np.array(output.history["height"]), b["stokes"])
        return (f"e_wet = {m.e_wet:.4g} (e_wet/e_dry = {m.e_wet / b['restitution']:.4g}), u_a = "
                f"{m.approach:.4g} u_in, St_a = {m.stokes_impact:.4g}, closest gap "
                f"{m.closest_gap:.3g} d at t_end = {sim.model.time:.4g} d/u_in "
                f"(d/Δx = {b['cells_per_d']})")

    attach_scene_output(simulation, config, HISTORY, summary)
    return simulation


register_kind(SceneKind(
    "bouncing_sphere", __doc__.split("\n")[0], (RUN_SECTION, BOUNCE, IBM_SECTION), build=build,
    derive=lambda c: {"density_ratio": 9.0 * c["bounce"]["stokes"] / c["bounce"]["reynolds"]},
    derived_doc={"density_ratio": "r = 9 St/Re"},
))
