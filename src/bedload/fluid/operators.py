"""Grid-aware operators: ghost filling, divergence, and the x–z plane means written to run files.

The stencils themselves are in ``_kernels``; this module knows the boundary conditions
(``bedload.grid.Grid``) and turns them into ghost values so that the kernels never branch.
"""

from __future__ import annotations

import numpy as np

from bedload.fluid import _kernels as K
from bedload.grid import Grid

_AXIS_FIRST = ((0, 1, 2), (1, 0, 2), (2, 0, 1))


def ghost_rules(grid: Grid, staggered: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``fill_ghost_layers`` mode and the wall values of each field and axis: (4, 3) arrays
    ``mode``, ``lower``, ``upper``, rows u, v, w and the pressure, columns the axes. Velocity:
    periodic copy (0), normal component of a staggered field at a wall (1), tangential
    component or cell-centred field (``staggered=False``) mirrored about the wall velocity (2);
    pressure: periodic copy or zero normal gradient (3)."""
    mode = np.zeros((4, 3), np.int64)
    lower, upper = np.zeros((4, 3)), np.zeros((4, 3))
    for a in range(3):
        for c in range(3):
            mode[c, a] = 0 if grid.periodic[a] else 1 if (staggered and a == c) else 2
            lower[c, a], upper[c, a] = grid.wall_velocity[a][0][c], grid.wall_velocity[a][1][c]
        mode[3, a] = 0 if grid.periodic[a] else 3
    return mode, lower, upper


def fill_velocity_ghosts(grid: Grid, velocity: list[np.ndarray], staggered: bool = True) -> None:
    """Fill the ghost layers of ``u, v, w`` in place (periodic copies, wall mirrors).

    Axes are filled one after the other over the full extent of the others, so edge and corner
    ghosts are consistent. At a wall: the normal component of a staggered field is 0 on the wall
    faces (``I = 1`` and ``n + 1``) and odd-reflected beyond (``I = 0``); a tangential component
    (every component of a cell-centred field, ``staggered=False``) gets the mirror
    ``2 U_wall − u_interior`` (``ghost_rules``). ``Projection.correct`` fills them inside its
    kernel, with the same values.
    """
    mode, lower, upper = ghost_rules(grid, staggered)
    for a in range(3):
        for c, f in enumerate(velocity):
            K.fill_ghost_layers(f.transpose(_AXIS_FIRST[a]), grid.cells[a], mode[c, a], lower[c, a], upper[c, a])


def fill_wall_faces(grid: Grid, velocity: list[np.ndarray]) -> None:
    """Fill only the ghost layers of the normal component at each wall (v at y walls, ...):
    its wall faces set to 0, and the odd reflection beyond, as ``fill_velocity_ghosts`` does.
    The divergence (``divergence_top``) and the IBM kernels (a neighbour on a wall face;
    periodic indices they wrap themselves) read nothing else past the unknowns, so a field
    that only feeds them needs one layer pass per walled axis instead of nine. The other ghost
    layers are left as they are (stale): ``fill_velocity_ghosts`` (or ``Projection.correct``)
    must follow before anything else reads the field."""
    for a in range(3):
        if not grid.periodic[a]:
            K.fill_ghost_layers(velocity[a].transpose(_AXIS_FIRST[a]), grid.cells[a], 1, 0.0, 0.0)


def divergence_top(grid: Grid) -> np.ndarray:
    """Index of the upper face of the last cell per axis for ``_kernels.divergence``: 1 on a
    periodic axis (the value its ghost copy holds), the wall face n + 1 on a walled one."""
    return np.array([1 if grid.periodic[a] else grid.cells[a] + 1 for a in range(3)], np.int64)


def fill_scalar_ghosts(grid: Grid, p: np.ndarray) -> None:
    """Ghosts of a cell-centred scalar: periodic copies, zero normal gradient at walls."""
    mode = ghost_rules(grid)[0][3]
    for a in range(3):
        K.fill_ghost_layers(p.transpose(_AXIS_FIRST[a]), grid.cells[a], mode[a], 0.0, 0.0)


def divergence(grid: Grid, velocity: list[np.ndarray], scale: float = 1.0) -> np.ndarray:
    """``scale · ∇_h·u`` at every cell centre, as a compact ``cells``-shaped array (the wall
    faces of ``velocity`` must be filled: ``fill_wall_faces``)."""
    out = np.empty(grid.cells)
    K.divergence(u=velocity[0], v=velocity[1], w=velocity[2], scale=scale / grid.dx, out=out,
                 top=divergence_top(grid))
    return out


def cell_centred(grid: Grid, velocity: list[np.ndarray]) -> list[np.ndarray]:
    """Each component linearly interpolated to the cell centres (compact ``cells`` shape)."""
    out = []
    for c, f in enumerate(velocity):
        lo = [slice(1, n + 1) for n in grid.cells]
        hi = list(lo)
        hi[c] = slice(2, grid.cells[c] + 2)
        out.append(0.5 * (f[tuple(lo)] + f[tuple(hi)]))
    return out


def velocity_gradient(grid: Grid, velocity: list[np.ndarray]) -> np.ndarray:
    """``∂u_i/∂x_j`` at the cell centres, shape ``(3, 3, nx, ny, nz)`` (second order).

    The diagonal comes from the two faces of the cell; off-diagonal terms are central
    differences of the cell-centred interpolants, using the ghost layers (a wall's mirror ghost
    gives the one-sided wall value).
    """
    n = grid.cells
    centred = [grid.zeros() for _ in range(3)]
    inner = tuple(slice(1, m + 1) for m in n)
    for c, u in enumerate(cell_centred(grid, velocity)):
        centred[c][inner] = u
    fill_velocity_ghosts(grid, centred, staggered=False)
    grad = np.empty((3, 3, *n))
    for i in range(3):
        for j in range(3):
            if i == j:
                hi = [slice(1, m + 1) for m in n]
                hi[i] = slice(2, n[i] + 2)
                grad[i, i] = (velocity[i][tuple(hi)] - velocity[i][inner]) / grid.dx
            else:
                plus = [slice(1, m + 1) for m in n]
                minus = list(plus)
                plus[j] = slice(2, n[j] + 2)
                minus[j] = slice(0, n[j])
                grad[i, j] = (centred[i][tuple(plus)] - centred[i][tuple(minus)]) / (2 * grid.dx)
    return grad


def plane_means(
    grid: Grid, velocity: list[np.ndarray], pressure: np.ndarray, viscosity: float, density: float
) -> dict[str, np.ndarray]:
    """x–z plane means at every cell-centre height y_j (``planes/*`` of the run file).

    Fluid only, so the fluid fraction ``1 − α`` is 1. Velocities are interpolated linearly to
    the cell centres before products are formed; ``eps_tau`` is the viscous stress
    ``η_f(∂_j u_i + ∂_i u_j)`` from ``velocity_gradient``; ``eps_p`` is the kinematic pressure
    times ``ρ_f`` (the solver's ``p`` is pressure / ρ_f).
    """
    inner = tuple(slice(1, n + 1) for n in grid.cells)
    u = cell_centred(grid, velocity)
    ny = grid.cells[1]
    eps_u = np.stack([c.mean(axis=(0, 2)) for c in u], axis=-1)
    eps_uu = np.empty((ny, 3, 3))
    for i in range(3):
        for j in range(3):
            eps_uu[:, i, j] = (u[i] * u[j]).mean(axis=(0, 2))
    grad = velocity_gradient(grid, velocity)
    tau = viscosity * (grad + grad.transpose(1, 0, 2, 3, 4))
    return {
        "y": grid.coordinates(None, 1)[1 : ny + 1],
        "eps": np.ones(ny),
        "eps_u": eps_u,
        "eps_uu": eps_uu,
        "eps_p": density * pressure[inner].mean(axis=(0, 2)),
        "eps_tau": np.moveaxis(tau.mean(axis=(2, 4)), -1, 0),
    }
