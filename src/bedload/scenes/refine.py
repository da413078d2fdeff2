"""Carrying a coupled state to another grid: the grains kept, the fluid velocity interpolated.

The reproduction at the paper's resolution starts from the d/Δx = 5 run at t ≈ 550/Γ̇ instead
of repeating its 550/Γ̇ of transient at d/Δx = 10 (``bedload run CONFIG --start-from CHK``).
The grains (positions, velocities, Gear history, contact springs) are the checkpoint's; each
velocity component is interpolated trilinearly from its staggered nodes on the coarse grid to
those of the fine one (ghost layers included, so wall faces come out right); the pressure
starts at zero and the loads of the last step are not carried (the first step recomputes both).
The clock goes on from the checkpoint's time. The finer fluid then adapts to the grains in its
first steps, the transient that ``stability_refined_bed`` maps.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bedload.errors import ConfigError
from bedload.fluid import operators as ops
from bedload.io.checkpoint import load_checkpoint

if TYPE_CHECKING:
    from bedload.scenes import SceneKind
    from bedload.simulation import Simulation


def start_from(simulation: Simulation, kind: SceneKind, checkpoint: str | Path) -> None:
    """Run ``simulation``, of scene kind ``kind``, from another run's ``checkpoint`` through the
    kind's ``carry_state`` (``bedload run --start-from``)."""
    if kind.carry_state is None:
        raise ConfigError(f"scene kind {kind.name!r} cannot start from another run's "
                          "checkpoint (--start-from)")
    state = load_checkpoint(checkpoint)["model"]
    carry = kind.carry_state
    simulation.run(start_from=lambda sim: carry(sim.model, state))


def node_coordinates(dx: float, shape: tuple[int, ...], component: int, axis: int) -> np.ndarray:
    """Coordinates along ``axis`` of the ghosted array of velocity ``component`` (``bedload.grid``:
    face I at (I − 1)Δx, centre at (I − ½)Δx)."""
    index = np.arange(shape[axis])
    return (index - 1.0) * dx if axis == component else (index - 0.5) * dx


def carry_coupled_state(model: Any, state: dict[str, Any]) -> None:
    """Load the coupled ``state`` (a checkpoint's ``model``) into ``model`` built on another
    grid of the same box (module docstring)."""
    from scipy.interpolate import RegularGridInterpolator

    if "fluid" not in state or "dem" not in state:
        raise ConfigError("the checkpoint is not of a coupled (bedload_couette) run")
    fluid = model.fluid
    if fluid.grid.stretched:
        raise ConfigError("a coupled state is carried onto uniform grids only: set [grid] "
                          "y_growth = 1 for a run that starts from another run's state")
    coarse_u = np.asarray(state["fluid"]["u"])
    coarse_cells_x = coarse_u.shape[0] - 2  # periodic x: n faces plus one ghost on each side
    coarse_dx = fluid.grid.box[0] / coarse_cells_x
    coarse_box = tuple(coarse_dx * (n - 2) for n in np.asarray(state["fluid"]["p"]).shape)
    if not np.allclose(coarse_box, fluid.grid.box, rtol=1e-9):
        raise ConfigError(f"the checkpoint's box {tuple(round(b, 6) for b in coarse_box)} is not "
                          f"this config's {tuple(fluid.grid.box)}")
    if len(state["dem"]["particles"]["position"]) != model.dem.particles.n:
        raise ConfigError("the checkpoint holds another number of grains than this config")
    model.dem.load_state(state["dem"])
    for c, name in enumerate("uvw"):
        coarse = np.asarray(state["fluid"][name])
        axes = [node_coordinates(coarse_dx, coarse.shape, c, a) for a in range(3)]
        interpolate = RegularGridInterpolator(axes, coarse, bounds_error=False, fill_value=None)
        fine = np.meshgrid(*[node_coordinates(fluid.grid.dx, fluid.velocity[c].shape, c, a)
                             for a in range(3)], indexing="ij")
        fluid.velocity[c][...] = interpolate(np.stack(fine, axis=-1))
    ops.fill_velocity_ghosts(fluid.grid, fluid.velocity)
    fluid.pressure[...] = 0.0
    fluid.time = float(state["fluid"]["time"])
    fluid.iteration = int(state["fluid"]["iteration"])
    model.time, model.iteration = fluid.time, fluid.iteration
    model.place_markers()
