"""Ghost layers filled inside the projection kernel (docs/fluid.md "Performance"), and only the
layers their readers use elsewhere, with the same bits as separate ghost passes."""

import numba
import numpy as np
import pytest

from bedload.fluid import _kernels as K
from bedload.fluid import operators as ops
from bedload.fluid.stepper import Projection
from bedload.grid import Grid

Z = (0.0, 0.0, 0.0)
MOVING = (((0.0, 0.4, -0.3), (0.0, -0.2, 0.7)), ((0.5, 0.0, -0.4), (1.5, 0.0, 2.0)),
          ((-0.6, 0.9, 0.0), (0.25, -1.1, 0.0)))
"""Different wall velocities on every wall (tangential parts only matter), so that a ghost
filled in another axis order would differ."""

GRIDS = [
    Grid((5, 7, 4), 0.1, (True, False, True), MOVING),
    Grid((4, 5, 6), 0.1, (False, False, False), MOVING),
    Grid((6, 4, 5), 0.1, (False, True, False), MOVING),
    Grid((3, 4, 5), 0.1, (True, True, True)),
]


@pytest.fixture(autouse=True, params=[1, 2])
def _threads(request):
    before = numba.get_num_threads()
    numba.set_num_threads(min(request.param, numba.config.NUMBA_NUM_THREADS))
    yield
    numba.set_num_threads(before)


def _bits(a: np.ndarray) -> np.ndarray:
    return a.view(np.int64)  # compares the sign of zeros too


def _random_fields(grid: Grid, seed: int) -> tuple[list[np.ndarray], np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.standard_normal(grid.shape) for _ in range(3)], rng.standard_normal(grid.shape)


@pytest.mark.parametrize("grid", GRIDS, ids=lambda g: "".join("p" if p else "w" for p in g.periodic))
def test_projection_fills_the_ghosts_of_the_separate_passes_bit_for_bit(grid):
    velocity, pressure = _random_fields(grid, 1)
    phi = np.random.default_rng(2).standard_normal(grid.shape)  # ghosts not filled: the kernel does it
    reference_phi = phi.copy()
    ops.fill_scalar_ghosts(grid, reference_phi)
    coef = 0.37
    Projection(grid, 1).correct(velocity, pressure, phi, coef * grid.dx)

    # the separate passes on the same interior, the ghosts overwritten with other values first
    reference_u, reference_p = _random_fields(grid, 4)
    inner = tuple(slice(1, n + 1) for n in grid.cells)
    for got, want in zip([*velocity, pressure], [*reference_u, reference_p], strict=True):
        want[inner] = got[inner]
    ops.fill_velocity_ghosts(grid, reference_u)
    ops.fill_scalar_ghosts(grid, reference_p)
    for got, want in zip([*velocity, pressure, phi], [*reference_u, reference_p, reference_phi], strict=True):
        np.testing.assert_array_equal(_bits(got), _bits(want))


@pytest.mark.parametrize("grid", GRIDS, ids=lambda g: "".join("p" if p else "w" for p in g.periodic))
def test_wall_faces_give_the_divergence_of_fully_filled_ghosts(grid):
    velocity = _random_fields(grid, 3)[0]
    full = [f.copy() for f in velocity]
    ops.fill_velocity_ghosts(grid, full)
    ops.fill_wall_faces(grid, velocity)
    np.testing.assert_array_equal(_bits(ops.divergence(grid, velocity)), _bits(ops.divergence(grid, full)))
    for a in range(3):  # the normal component's layers at a wall are those of the full fill
        layers = [slice(1, n + 1) for n in grid.cells]
        layers[a] = slice(None)
        same = np.array_equal(_bits(velocity[a][tuple(layers)]), _bits(full[a][tuple(layers)]))
        assert same != grid.periodic[a]  # a periodic axis's ghosts are left stale (random here)


def test_divergence_reads_periodic_upper_faces_without_their_ghosts():
    grid = GRIDS[3]
    velocity = _random_fields(grid, 5)[0]
    full = [f.copy() for f in velocity]
    ops.fill_velocity_ghosts(grid, full)
    got = ops.divergence(grid, velocity)
    inner = tuple(slice(1, n + 1) for n in grid.cells)
    want = sum((np.roll(full[c], -1, axis=c) - full[c])[inner] for c in range(3)) / grid.dx
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 / grid.dx)


def test_fill_ghost_layers_keeps_its_rule_per_mode():
    f = np.arange(5 * 2 * 3, dtype=np.float64).reshape(5, 2, 3) + 1.0
    for mode, lower, upper, want in ((0, 0.0, 0.0, (f[3], f[1])), (2, 1.5, -2.0, (3.0 - f[1], -4.0 - f[3])),
                                     (3, 0.0, 0.0, (f[1], f[3]))):
        g = f.copy()
        K.fill_ghost_layers(g, 3, mode, lower, upper)
        np.testing.assert_array_equal(g[0], want[0])
        np.testing.assert_array_equal(g[4], want[1])
    g = f.copy()
    K.fill_ghost_layers(g, 3, 1, 0.0, 0.0)
    assert not g[1].any() and not g[4].any()
    np.testing.assert_array_equal(g[0], -f[2])
