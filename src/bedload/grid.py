"""Staggered (MAC) grid with one boundary condition per axis, uniform or stretched along y.

Geometry
--------
``cells = (nx, ny, nz)`` cells in a box ``[0, Lx] × [0, Ly] × [0, Lz]`` (x streamwise, y
vertical/wall-normal, z spanwise), of size ``dx`` along x and z and, by default, along y too.
Each axis is either *periodic* or bounded by two no-slip *walls* (at 0 and at L), each wall with
a prescribed velocity whose normal component is zero (the moving top wall of a Couette flow).

A walled y axis may instead have ``y_faces``: the ny + 1 face heights from 0 to Ly, strictly
increasing (``stretched_y_faces`` builds the bedload box's: Δy = dx up to a height, then
growing geometrically to a cap). Cell ``J`` then spans ``[y_faces[J-1], y_faces[J]]``, height
``h_J``; its centre is the midpoint, and the faces' unknown ``v`` is bounded by the two
neighbouring centres, a distance ``g_J`` apart (``y_centre_distances``). The positions below
hold along x and z always, and along y with ``dx`` read as the local spacing.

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
the normal wall face is 0. With ghosts filled, every stencil loop is branch-free. On a
stretched y the ghost *positions* are mirrored about the walls too (the ghost centre half a
first cell below the wall), so the mirror ghost still gives the wall value by linear
interpolation.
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
    """MAC grid: cell counts, spacing, periodicity and wall velocities per axis.

    ``wall_velocity[a]`` is ``((U, V, W) at the lower wall, (U, V, W) at the upper wall)`` of a
    walled axis ``a`` (ignored for a periodic axis); its component along ``a`` must be zero.
    ``y_faces``: None (uniform, Δy = dx) or the ny + 1 face heights of a walled y axis, from 0,
    strictly increasing (a tuple, so the grid stays hashable).
    """

    cells: tuple[int, int, int]
    dx: float
    periodic: tuple[bool, bool, bool]
    wall_velocity: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = field(
        default=(((0.0,) * 3, (0.0,) * 3),) * 3
    )
    y_faces: tuple[float, ...] | None = None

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
        if self.y_faces is not None:
            # a tuple of floats, so that the frozen grid stays hashable whatever sequence came in
            object.__setattr__(self, "y_faces", tuple(float(f) for f in self.y_faces))
            problem = _y_faces_problem(self.y_faces, self.cells[1], self.periodic[1])
            if problem is not None:
                raise ConfigError(f"grid y_faces: {problem}")

    @property
    def shape(self) -> tuple[int, int, int]:
        """Shape of every field array (cells plus one ghost layer per side)."""
        return tuple(n + 2 for n in self.cells)  # type: ignore[return-value]

    @property
    def box(self) -> tuple[float, float, float]:
        lengths = [n * self.dx for n in self.cells]
        if self.y_faces is not None:
            lengths[1] = float(self.y_faces[-1])
        return tuple(lengths)  # type: ignore[return-value]

    @property
    def stretched(self) -> bool:
        """Whether y has its own face heights (``y_faces``; uniform ones included)."""
        return self.y_faces is not None

    @property
    def y_face_heights(self) -> np.ndarray:
        """The ny + 1 face heights 0 .. Ly."""
        if self.y_faces is None:
            return np.arange(self.cells[1] + 1, dtype=np.float64) * self.dx
        return np.array(self.y_faces, dtype=np.float64)

    @property
    def y_cell_heights(self) -> np.ndarray:
        """h_J of the cells J = 1 .. ny (exactly dx on a uniform grid, so that every factor
        built from it is exactly 1 there)."""
        if self.y_faces is None:
            return np.full(self.cells[1], self.dx)
        return np.diff(self.y_face_heights)

    @property
    def y_centre_distances(self) -> np.ndarray:
        """g_J, J = 1 .. ny + 1: the distance across face J between the centres of cells J − 1
        and J, ``(h_{J−1} + h_J)/2``; at a wall the ghost centre is the mirror of the first
        one, so g is that cell's height (a periodic y: the two cells across the copy)."""
        h = self.y_cell_heights
        below = np.concatenate([h[-1:] if self.periodic[1] else h[:1], h])
        above = np.concatenate([h, h[:1] if self.periodic[1] else h[-1:]])
        return 0.5 * (below + above)

    @property
    def uniform_top(self) -> float:
        """The height up to which Δy = dx (within 1e-9 dx): Ly on a uniform grid."""
        steady = np.abs(self.y_cell_heights - self.dx) <= 1e-9 * self.dx
        first_other = int(np.argmin(steady)) if not steady.all() else self.cells[1]
        return float(self.y_face_heights[first_other])

    @property
    def min_spacing(self) -> float:
        """The smallest cell size over the three axes (dx on a uniform grid)."""
        return min(self.dx, float(self.y_cell_heights.min()))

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
        """Coordinates along ``axis`` of every index 0 .. n+1 of a component's array (on a
        stretched y the ghosts are the mirrors about the walls of the points they mirror)."""
        if axis == 1 and self.y_faces is not None:
            faces = self.y_face_heights
            if component == 1:  # v: face J at faces[J-1]; ghost 0 mirrors face 2 (v_0 = −v_2)
                return np.concatenate([-faces[1:2], faces])
            centres = 0.5 * (faces[:-1] + faces[1:])
            return np.concatenate([-centres[:1], centres, 2.0 * faces[-1] - centres[-1:]])
        index = np.arange(self.cells[axis] + 2, dtype=np.float64)
        offset = 1.0 if axis == component else 0.5
        return (index - offset) * self.dx

    def mesh(self, component: int | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Broadcastable (x, y, z) coordinate arrays of a component's full (ghosted) array."""
        x, y, z = (self.coordinates(component, a) for a in range(3))
        return x[:, None, None], y[None, :, None], z[None, None, :]

    def zeros(self) -> np.ndarray:
        return np.zeros(self.shape)


def _y_faces_problem(faces: tuple[float, ...], ny: int, periodic_y: bool) -> str | None:
    """Why ``faces`` cannot be the y faces of ``ny`` cells (None: they can)."""
    if periodic_y:
        return "a periodic y axis is transformed in the solvers and cannot be stretched (walls in y only)"
    if len(faces) != ny + 1:
        return f"expected ny + 1 = {ny + 1} face heights, got {len(faces)}"
    y = np.asarray(faces, dtype=np.float64)
    if not np.all(np.isfinite(y)):
        return "face heights must be finite numbers"
    if y[0] != 0.0:
        return f"the first face is the lower wall and must be at 0, got {y[0]!r}"
    if not np.all(np.diff(y) > 0.0):
        return f"face heights must increase strictly (first failure after face {int(np.argmin(np.diff(y) > 0))})"
    return None


def stretched_y_faces(uniform_cells: int, dx: float, height: float, growth: float,
                      max_ratio: float) -> tuple[float, ...]:
    """Face heights uniform (Δy = ``dx``) over ``uniform_cells`` cells from the wall at 0, then
    each cell ``growth`` times the one below, capped at ``max_ratio · dx``, up to ``height``.

    Why: the bed needs Δy = dx (the IBM's spacing) where the grains are, the laminar flow above
    it is nearly linear and is resolved as well by fewer, taller cells; a constant ratio per
    cell keeps the stretching smooth (second order, docs/fluid.md "Stretched y grid").

    Ending exactly at ``height``: of the stretched cells (those above ``uniform_cells · dx``),
    the smallest number whose heights reach ``height`` is taken and all of them are scaled by
    one factor s ≤ 1, so the faces end at ``height`` exactly, the cap still holds and the
    ratio between consecutive stretched cells stays ``growth`` (or 1 where capped); only the
    step from the last uniform cell to the first stretched one becomes s · growth. Where that
    would make the first stretched cell shorter than dx (s · growth < 1), one cell fewer is
    taken and scaled by s > 1 instead (the cap then exceeded by that factor, less than one
    capped cell over the stretched height); a height that leaves less than dx above the uniform
    part is refused.
    """
    if not (int(uniform_cells) == uniform_cells and uniform_cells >= 1):
        raise ConfigError(f"stretched y: uniform_cells = {uniform_cells!r}, expected an integer >= 1")
    if not (dx > 0 and growth >= 1.0 and max_ratio >= 1.0 and np.isfinite([dx, growth, max_ratio]).all()):
        raise ConfigError(f"stretched y: expected dx > 0, growth >= 1 and max_ratio >= 1; got dx = {dx!r}, "
                          f"growth = {growth!r}, max_ratio = {max_ratio!r}")
    y_uniform = uniform_cells * dx
    rest = height - y_uniform
    if not (np.isfinite(height) and rest > -1e-12 * height):
        raise ConfigError(f"stretched y: height {height!r} is below the uniform part, {uniform_cells} × {dx!r}")
    uniform = [j * dx for j in range(int(uniform_cells))]
    if rest <= 1e-12 * height:
        return (*uniform, float(height))
    steps, size, total = [], dx, 0.0
    while total < rest * (1.0 - 1e-12):
        size = min(size * growth, max_ratio * dx)
        steps.append(size)
        total += size
    scale = rest / total
    if scale * steps[0] < dx * (1.0 - 1e-12) and len(steps) > 1:
        steps = steps[:-1]  # one cell fewer, stretched by s > 1 instead
        scale = rest / sum(steps)
    if scale * steps[0] < dx * (1.0 - 1e-12):
        raise ConfigError(
            f"stretched y: the height {height!r} leaves {rest:.6g} above the uniform part, which "
            f"would need a stretched cell shorter than dx = {dx!r}; change the height or the "
            "uniform cells by a cell or more"
        )
    faces = y_uniform + np.cumsum(np.array(steps) * scale)
    faces[-1] = height
    return (*uniform, y_uniform, *(float(f) for f in faces[:-1]), float(height))
