"""Grid-aware operators: ghost filling, the y spacing factors, divergence, and the x–z plane
means written to run files.

The stencils themselves are in ``_kernels``; this module knows the boundary conditions
(``bedload.grid.Grid``) and turns them into ghost values so that the kernels never branch, and
the y spacing into per-row factors (``y_factors``) so that they need no spacing of their own.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from bedload.fluid import _kernels as K
from bedload.grid import Grid

_AXIS_FIRST = ((0, 1, 2), (1, 0, 2), (2, 0, 1))


class YFactors(NamedTuple):
    """The y stencils' spacing relative to dx, per component row: arrays (3, ny + 2) indexed
    ``[c, J]`` with J the y index of component c's array (rows 0 = u, 1 = v, 2 = w; u, w and the
    pressure share the cell-centred rows). Every entry is exactly 1 (``centre`` 2) on a uniform
    grid, so the kernels' uniform bits are kept: x · 1.0 == x.

    Finite volumes on the stretched y (the CaNS discretisation, Costa 2018): the control volume
    of a cell-centred unknown (u, w, p) has height h_J, that of v at face J the distance g_J
    between the centres around it (``Grid.y_centre_distances``)::

        flux[c, J]    dx / (control-volume height): what the y-flux difference, the y part of
                      the divergence (row 0) and the gradient at a v face (row 1) are scaled by
        below[c, J]   dx² / (height · the spacing below): δ²_y f = below (f_{J−1} − f_J)
        above[c, J]   dx² / (height · the spacing above):           + above (f_{J+1} − f_J)
        centre[c, J]  below + above

    (cell rows: dx²/(h_J g_J) and dx²/(h_J g_{J+1}); v rows: dx²/(g_J h_{J−1}) and
    dx²/(g_J h_J)). The ghost rows use the mirrored spacings (h_0 = h_1, h_{ny+1} = h_ny).
    """

    flux: np.ndarray
    below: np.ndarray
    above: np.ndarray
    centre: np.ndarray


def y_factors(grid: Grid) -> YFactors:
    """The ``YFactors`` of ``grid`` (all ones on a uniform one)."""
    dx, ny = grid.dx, grid.cells[1]
    h = grid.y_cell_heights
    h = np.concatenate([h[:1], h, h[-1:]])  # J = 0 .. ny + 1, ghosts mirrored
    g = grid.y_centre_distances  # faces J = 1 .. ny + 1
    g = np.concatenate([g[:1], g, g[-1:]])  # J = 0 .. ny + 2
    cell_flux, face_flux = dx / h, dx / g[: ny + 2]
    cell = (cell_flux * (dx / g[: ny + 2]), cell_flux * (dx / g[1:]))
    face = (face_flux * (dx / np.concatenate([h[:1], h[:-1]])), face_flux * (dx / h))
    flux = np.stack([cell_flux, face_flux, cell_flux])
    below = np.stack([cell[0], face[0], cell[0]])
    above = np.stack([cell[1], face[1], cell[1]])
    return YFactors(flux, below, above, below + above)


def y_rows(grid: Grid, component: int | None) -> tuple[np.ndarray, np.ndarray] | None:
    """``(below, above)`` of the y second difference over the unknowns of a component (None:
    the pressure) for the tridiagonal solvers; None on a periodic y (transformed, never
    stretched)."""
    if grid.periodic[1]:
        return None
    f = y_factors(grid)
    row = 0 if component is None else component
    lo, hi = grid.interior(component)[1]
    return f.below[row, lo:hi].copy(), f.above[row, lo:hi].copy()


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
                 top=divergence_top(grid), y_flux=y_factors(grid).flux[0])
    return out


def cell_centred(grid: Grid, velocity: list[np.ndarray]) -> list[np.ndarray]:
    """Each component linearly interpolated to the cell centres (compact ``cells`` shape; a
    centre is its two faces' midpoint on a stretched y too)."""
    out = []
    for c, f in enumerate(velocity):
        lo = [slice(1, n + 1) for n in grid.cells]
        hi = list(lo)
        hi[c] = slice(2, grid.cells[c] + 2)
        out.append(0.5 * (f[tuple(lo)] + f[tuple(hi)]))
    return out


def velocity_gradient(grid: Grid, velocity: list[np.ndarray]) -> np.ndarray:
    """``∂u_i/∂x_j`` at the cell centres, shape ``(3, 3, nx, ny, nz)`` (second order).

    The diagonal comes from the two faces of the cell (over its height h_J along y);
    off-diagonal terms are central differences of the cell-centred interpolants, using the
    ghost layers (a wall's mirror ghost gives the one-sided wall value). Along a stretched y
    the central difference is the three-point one of unequal spacings g_J (below) and g_{J+1}
    (above), exact for a quadratic, ``[g_J² (f_{J+1} − f_J) + g_{J+1}² (f_J − f_{J−1})] /
    (g_J g_{J+1} (g_J + g_{J+1}))``.
    """
    n = grid.cells
    centred = [grid.zeros() for _ in range(3)]
    inner = tuple(slice(1, m + 1) for m in n)
    for c, u in enumerate(cell_centred(grid, velocity)):
        centred[c][inner] = u
    fill_velocity_ghosts(grid, centred, staggered=False)
    # the cells' extent along each axis (h_J along y: dx exactly when uniform, the same bits)
    extent = (grid.dx, grid.y_cell_heights[None, :, None], grid.dx)
    g = grid.y_centre_distances
    below, above = g[:-1][None, :, None], g[1:][None, :, None]
    grad = np.empty((3, 3, *n))
    for i in range(3):
        for j in range(3):
            if i == j:
                hi = [slice(1, m + 1) for m in n]
                hi[i] = slice(2, n[i] + 2)
                grad[i, i] = (velocity[i][tuple(hi)] - velocity[i][inner]) / extent[i]
                continue
            plus = [slice(1, m + 1) for m in n]
            minus = list(plus)
            plus[j] = slice(2, n[j] + 2)
            minus[j] = slice(0, n[j])
            f_plus, f_minus = centred[i][tuple(plus)], centred[i][tuple(minus)]
            if j == 1 and grid.stretched:
                f = centred[i][inner]
                grad[i, j] = (below**2 * (f_plus - f) + above**2 * (f - f_minus)) / (below * above * (below + above))
            else:
                grad[i, j] = (f_plus - f_minus) / (2 * grid.dx)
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
