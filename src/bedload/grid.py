"""Uniform staggered (MAC) grid with one boundary condition per axis.

Geometry
--------
``cells = (nx, ny, nz)`` cells of equal size ``dx`` in a box ``[0, Lx] × [0, Ly] × [0, Lz]``
(x streamwise, y vertical/wall-normal, z spanwise). Each axis is either *periodic* or bounded by
two no-slip *walls* (at 0 and at L), each wall with a prescribed velocity whose normal component
is zero (the moving top wall of a Couette flow).

Array layout (the contract with every kernel, the IBM and the writers)
-----------------------------------------------------------------------
Every field — the velocity components ``u, v, w`` and the pressure ``p`` — is a C-ordered
float64 array of shape ``(nx + 2, ny + 2, nz + 2)`` indexed ``[I, J, K]`` = ``[x, y, z]``, with
**one ghost layer** on each side. Index ``I`` along an axis means

- cell centre  at ``(I - 1/2) dx``  (pressure; and every velocity component across the axes it
  is not normal to), interior cells ``I = 1 .. n``;
- face         at ``(I - 1) dx``    (the velocity component normal to that axis), so face
  ``I`` is the lower face of cell ``I``.

So ``u[I, J, K]`` sits at ``((I-1) dx, (J-1/2) dx, (K-1/2) dx)``, ``v[I, J, K]`` at
``((I-1/2) dx, (J-1) dx, (K-1/2) dx)``, ``w[I, J, K]`` at ``((I-1/2) dx, (J-1/2) dx, (K-1) dx)``.

Unknowns along an axis of ``n`` cells (``Grid.interior(component)``):

============  ====================  ===========================================
              periodic              walls
============  ====================  ===========================================
face (normal) ``I = 1 .. n``        ``I = 2 .. n``; ``I = 1`` and ``I = n + 1`` are the
                                    walls (kept at 0)
centre        ``I = 1 .. n``        ``I = 1 .. n``; ghosts ``I = 0``, ``n + 1`` are mirrors
============  ====================  ===========================================

Ghost values (``bedload.fluid.operators.fill_ghosts``): periodic axes copy the opposite
interior layer; at a wall the tangential ghost is the mirror ``2 U_wall − u_interior`` (so the
linear interpolation to the wall gives ``U_wall``; this is the "mirror ghost-cell" closure),
the normal wall face is 0. With ghosts filled, every stencil loop is branch-free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bedload.errors import ConfigError
from bedload.machine import grid_size_problem

AXES = "xyz"


@dataclass(frozen=True)
class Grid:
    """Uniform MAC grid: cell counts, spacing, periodicity and wall velocities per axis.

    ``wall_velocity[a]`` is ``((U, V, W) at the lower wall, (U, V, W) at the upper wall)`` of a
    walled axis ``a`` (ignored for a periodic axis); its component along ``a`` must be zero.
    """

    cells: tuple[int, int, int]
    dx: float
    periodic: tuple[bool, bool, bool]
    wall_velocity: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = field(
        default=(((0.0,) * 3, (0.0,) * 3),) * 3
    )

    def __post_init__(self) -> None:
        if len(self.cells) != 3 or any(int(n) < 1 for n in self.cells):
            raise ConfigError(f"grid cells = {self.cells!r}: expected three positive integers")
        # a scene that builds its grid from keys without a derived cell count meets it here,
        # before any array is allocated
        problem = grid_size_problem(math.prod(int(n) for n in self.cells))
        if problem is not None:
            raise ConfigError(f"grid cells = {self.cells!r}: {problem}")
        if not (self.dx > 0 and np.isfinite(self.dx)):
            raise ConfigError(f"grid spacing dx = {self.dx!r}: expected a positive number")
        for a in range(3):
            if not self.periodic[a] and self.cells[a] < 2:
                raise ConfigError(
                    f"grid: a walled {AXES[a]} axis needs at least 2 cells, got {self.cells[a]}"
                )
            if not self.periodic[a]:
                for side in range(2):
                    if self.wall_velocity[a][side][a] != 0.0:
                        raise ConfigError(
                            f"wall velocity on the {('lower', 'upper')[side]} {AXES[a]} wall has a "
                            f"normal component {self.wall_velocity[a][side][a]!r}; walls cannot move "
                            "through the fluid"
                        )

    @property
    def shape(self) -> tuple[int, int, int]:
        """Shape of every field array (cells plus one ghost layer per side)."""
        return tuple(n + 2 for n in self.cells)  # type: ignore[return-value]

    @property
    def box(self) -> tuple[float, float, float]:
        return tuple(n * self.dx for n in self.cells)  # type: ignore[return-value]

    @property
    def n_cells(self) -> int:
        return int(np.prod(self.cells))

    def interior(self, component: int | None) -> tuple[tuple[int, int], ...]:
        """Index range ``[lo, hi)`` per axis of the unknowns of a velocity component (0, 1, 2)
        or of the pressure (``None``)."""
        ranges = []
        for a, n in enumerate(self.cells):
            lo = 2 if (a == component and not self.periodic[a]) else 1
            ranges.append((lo, n + 1))
        return tuple(ranges)

    def interior_slices(self, component: int | None) -> tuple[slice, slice, slice]:
        return tuple(slice(lo, hi) for lo, hi in self.interior(component))  # type: ignore[return-value]

    def coordinates(self, component: int | None, axis: int) -> np.ndarray:
        """Coordinates along ``axis`` of every index 0 .. n+1 of a component's array."""
        index = np.arange(self.cells[axis] + 2, dtype=np.float64)
        offset = 1.0 if axis == component else 0.5
        return (index - offset) * self.dx

    def mesh(self, component: int | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Broadcastable (x, y, z) coordinate arrays of a component's full (ghosted) array."""
        x, y, z = (self.coordinates(component, a) for a in range(3))
        return x[:, None, None], y[None, :, None], z[None, None, :]

    def zeros(self) -> np.ndarray:
        return np.zeros(self.shape)
