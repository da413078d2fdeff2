"""``FluidColumn``: the x–z-averaged fluid of the Couette cell, one velocity per y cell.

The unresolved rung's fluid phase (docs/unresolved.md). Cells j = 0 … ny−1 of height Δy tile
[0, L_y], centres y_j = (j + ½)Δy; the bottom wall (y = 0) is at rest, the lid (y = L_y) moves at
``top_velocity``. The streamwise (x) and spanwise (z) velocities obey

    ρ_f ε ∂u/∂t = ∂/∂y (η ∂u/∂y) − β u + s,

the 1-D form of the paper's fluid momentum balance (44) with the fluid phase's stress η ∂u/∂y
(η on the faces, ``face_viscosity``: the clear fluid's η_f unless the model sets the law of
eq. 32) and the drag of the grains in each cell, implicit through β, the sum of their drag
coefficients per unit volume, with the rest of it in the source s (``bedload.unresolved.model``). The vertical velocity
is zero: the x–z mean of the fluid's vertical flux vanishes with the grains' (at rest on
average), and the pressure, hydrostatic, takes the vertical drag (docs/unresolved.md).

Backward Euler, the stress and the drag implicit: one tridiagonal solve per step, unconditionally
stable, first order in Δt. The face stresses are η_{j+½} (u_{j+1} − u_j)/Δy, η_0 (u_0 − U_bottom)/(Δy/2)
and η_top (U_top − u_{ny−1})/(Δy/2) at the walls, so a steady Couette profile is exact for a
viscosity constant between neighbouring centres (and a linear profile for a uniform one).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bedload.unresolved._kernels import solve_tridiagonal

SOLVED = (0, 2)
"""The velocity components the column advances (x, z); y stays 0."""


class FluidColumn:
    """The 1-D fluid of ``cells`` cells of height ``dy`` (module docstring).

    ``velocity`` (3, cells): the cell velocities; ``time``, ``iteration`` its clock;
    ``face_viscosity`` (cells + 1): η on the faces y = jΔy, walls included (``viscosity``, the
    clear fluid's, until set).
    """

    def __init__(self, cells: int, dy: float, viscosity: float, density: float = 1.0,
                 top_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 dt_max: float = math.inf):
        if cells < 2:
            raise ValueError(f"a fluid column needs at least 2 cells, got {cells}")
        self.cells, self.dy = int(cells), float(dy)
        self.viscosity, self.density = float(viscosity), float(density)
        self.top_velocity = np.asarray(top_velocity, dtype=np.float64)
        self.dt_max = float(dt_max)
        self.velocity = np.zeros((3, self.cells))
        self.face_viscosity = np.full(self.cells + 1, self.viscosity)
        self.time = 0.0
        self.iteration = 0

    @property
    def height(self) -> float:
        return self.cells * self.dy

    @property
    def y(self) -> np.ndarray:
        """Cell-centre heights y_j = (j + ½)Δy."""
        return (np.arange(self.cells) + 0.5) * self.dy

    def stable_dt(self) -> float:
        """The column alone is unconditionally stable (implicit): only ``dt_max`` bounds it."""
        return self.dt_max

    def step(self, dt: float, eps: np.ndarray, drag: np.ndarray, source: np.ndarray) -> None:
        """Advance x and z by ``dt``: ``eps`` (cells) the fluid fraction ε, ``drag`` (cells) β,
        ``source`` (cells, 3) s (module docstring)."""
        dy = self.dy
        inertia = self.density * eps * dy / dt
        conductance = self.face_viscosity / dy  # between neighbouring centres
        conductance[[0, -1]] *= 2.0  # centre to wall: half a cell
        lower = -conductance[:-1].copy()
        upper = -conductance[1:].copy()
        lower[0] = upper[-1] = 0.0
        diagonal = inertia + drag * dy + conductance[:-1] + conductance[1:]
        rhs = np.empty((self.cells, len(SOLVED)))
        for k, c in enumerate(SOLVED):
            rhs[:, k] = inertia * self.velocity[c] + source[:, c] * dy
            rhs[-1, k] += conductance[-1] * self.top_velocity[c]  # the bottom wall is at rest
        solve_tridiagonal(lower=lower, diagonal=diagonal, upper=upper, rhs=rhs)
        for k, c in enumerate(SOLVED):
            self.velocity[c] = rhs[:, k]
        self.time += dt
        self.iteration += 1

    def face_stress(self) -> np.ndarray:
        """η ∂u/∂y (3, cells + 1) on the faces y = jΔy, the two walls included."""
        dy, u = self.dy, self.velocity
        gradient = np.empty((3, self.cells + 1))
        gradient[:, 1:-1] = (u[:, 1:] - u[:, :-1]) / dy
        gradient[:, 0] = u[:, 0] / (0.5 * dy)
        gradient[:, -1] = (self.top_velocity - u[:, -1]) / (0.5 * dy)
        return self.face_viscosity * gradient

    def cell_stress(self) -> np.ndarray:
        """η ∂u/∂y (3, cells) at the cell centres: the mean of the two faces."""
        faces = self.face_stress()
        return 0.5 * (faces[:, 1:] + faces[:, :-1])

    def state(self) -> dict[str, Any]:
        return {"velocity": self.velocity.copy(), "time": self.time, "iteration": self.iteration}

    def load_state(self, state: dict[str, Any]) -> None:
        self.velocity[...] = np.asarray(state["velocity"], dtype=np.float64)
        self.time = float(state["time"])
        self.iteration = int(state["iteration"])
