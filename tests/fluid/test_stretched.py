"""The stretched y grid (``Grid.y_faces``): geometry, bad input, the solvers against dense
matrices built here from the face heights, and the flow solutions that check the order.

Every expected value is independent of the code under test: analytic solutions, or numpy dense
operators assembled in this file from the face heights alone. The bands on the observed orders
were fixed before the first run: 2 ± 0.2 for the steady and operator studies, 2 ± 0.3 for the
transient Couette start-up (its time error and the impulsive start in the coarse lid cells).
"""

import math

import numpy as np
import pytest

from bedload.errors import ConfigError
from bedload.fluid import operators as ops
from bedload.fluid.direct import TransformSolver
from bedload.fluid.model import FluidModel
from bedload.grid import Grid, stretched_y_faces
from bedload.validation.cases.fluid import couette_exact

pytestmark = pytest.mark.usefixtures("one_thread")
Z = (0.0, 0.0, 0.0)
LID = ((Z, Z), (Z, (1.0, 0.0, 0.0)), (Z, Z))
STEADY_BAND = (1.8, 2.2)
TRANSIENT_BAND = (1.7, 2.3)


def _helper_faces(level: int) -> tuple[float, tuple[float, ...]]:
    """(dx, faces) of the bedload-like stretching over H = 1 at refinement ``level``: uniform up
    to 0.25, then a growth of 1.1 per cell at level 0 (its square root per level: the same
    stretching function refined), capped at 3 dx."""
    dx = 1.0 / (32 * 2**level)
    return dx, stretched_y_faces(8 * 2**level, dx, 1.0, 1.1 ** (0.5**level), 3.0)


def _smooth_faces(ny: int) -> tuple[float, ...]:
    """Faces of a smooth (analytic) mapping of [0, 1], cells growing about fourfold from the
    bottom to the top: refining ny refines the same mapping exactly."""
    xi = np.arange(ny + 1) / ny
    y = (np.exp(1.4 * xi) - 1.0) / (math.exp(1.4) - 1.0)
    y[0], y[-1] = 0.0, 1.0
    return tuple(y)


def _grid(faces, dx, nxz=3, walls=LID):
    return Grid((nxz, len(faces) - 1, nxz), dx, (True, False, True), walls, y_faces=tuple(faces))


# ----------------------------------------------------------------------------- geometry


def test_stretched_faces_are_uniform_then_geometric_capped_and_end_at_the_height():
    dx, height = 0.1, 20.0
    faces = np.array(stretched_y_faces(110, dx, height, 1.05, 4.0))
    h = np.diff(faces)
    assert faces[0] == 0.0 and faces[-1] == height
    np.testing.assert_allclose(h[:110], dx, rtol=1e-12)
    stretched = h[110:]
    ratio = stretched[1:] / stretched[:-1]
    growing = int(np.argmax(np.abs(ratio - 1.05) > 1e-12))  # cells that grew by 1.05 exactly
    assert growing > 20
    np.testing.assert_allclose(ratio[:growing], 1.05, rtol=1e-12)  # one scale factor on all of them
    assert 1.0 < ratio[growing] < 1.05  # the step onto the cap
    np.testing.assert_allclose(ratio[growing + 1:], 1.0, rtol=1e-12)  # the capped part
    np.testing.assert_allclose(stretched[growing + 1:], stretched[-1], rtol=1e-12)
    # the cap, scaled by s >= 1 − (one capped cell)/(the stretched height), here 9
    assert 4.0 * dx * (1 - 4.0 * dx / 9.0) <= stretched[-1] <= 4.0 * dx * (1 + 1e-12)
    assert 1.0 <= stretched[0] / dx <= 1.05
    g = _grid(faces, dx)
    assert g.uniform_top == pytest.approx(11.0, rel=1e-12)
    assert g.min_spacing == pytest.approx(dx, rel=1e-12)
    assert g.box == (3 * dx, height, 3 * dx)
    assert g.cells[1] < 0.75 * height / dx  # the point: fewer cells than a uniform grid (200)
    with pytest.raises(ConfigError, match="shorter than dx"):
        stretched_y_faces(10, 0.1, 1.0 + 0.05, 1.2, 4.0)
    # 7 d above 13 d at dx = 0.2, growth 1.05: the smallest count reaching 7 d overshoots by
    # most of a capped cell, so one cell fewer is stretched up instead of refusing
    faces = np.array(stretched_y_faces(65, 0.2, 20.0, 1.05, 4.0))
    h = np.diff(faces)[65:]
    assert faces[-1] == 20.0 and h[0] >= 0.2 * (1 - 1e-12)
    ratio = h[1:] / h[:-1]
    np.testing.assert_allclose(ratio[:10], 1.05, rtol=1e-12)
    assert h.max() <= 4.0 * 0.2 * (1 + 4.0 * 0.2 / 7.0)


def test_stretched_coordinates_mirror_the_ghosts_about_the_walls():
    faces = (0.0, 0.1, 0.25, 0.5, 1.0)
    g = _grid(faces, 0.1)
    centres = g.coordinates(None, 1)
    np.testing.assert_allclose(centres, [-0.05, 0.05, 0.175, 0.375, 0.75, 1.25])
    np.testing.assert_array_equal(g.coordinates(0, 1), centres)
    np.testing.assert_allclose(g.coordinates(1, 1), [-0.1, 0.0, 0.1, 0.25, 0.5, 1.0])
    np.testing.assert_allclose(g.y_cell_heights, [0.1, 0.15, 0.25, 0.5])
    np.testing.assert_allclose(g.y_centre_distances, np.diff(centres))
    assert g.uniform_top == pytest.approx(0.1)
    assert hash(g) == hash(_grid(list(faces), 0.1)) and g == _grid(list(faces), 0.1)
    uniform = Grid((3, 4, 3), 0.25, (True, False, True))
    assert uniform.uniform_top == 1.0 and uniform.min_spacing == 0.25 and not uniform.stretched


@pytest.mark.parametrize(
    "faces, periodic, words",
    [
        ((0.0, 0.1, 0.1, 0.3, 0.4), (True, False, True), "increase strictly"),
        ((0.0, 0.2, 0.1, 0.3, 0.4), (True, False, True), "increase strictly"),
        ((0.05, 0.1, 0.2, 0.3, 0.4), (True, False, True), "lower wall and must be at 0"),
        ((0.0, 0.1, 0.2, 0.3), (True, False, True), "expected ny \\+ 1 = 5"),
        ((0.0, 0.1, 0.2, 0.3, 0.4, 0.5), (True, False, True), "expected ny \\+ 1 = 5"),
        ((0.0, 0.1, float("nan"), 0.3, 0.4), (True, False, True), "finite"),
        ((0.0, 0.1, 0.2, 0.3, 0.4), (True, True, True), "periodic y"),
    ],
)
def test_bad_y_faces_raise_one_config_error(faces, periodic, words):
    with pytest.raises(ConfigError, match=f"grid y_faces: .*{words}"):
        Grid((4, 4, 4), 0.1, periodic, y_faces=faces)


def test_a_periodic_y_transform_refuses_stretched_rows():
    with pytest.raises(ValueError, match="periodic y"):
        TransformSolver((4, 4, 4), ("periodic",) * 3, y_rows=(np.ones(4), np.ones(4)))


# ----------------------------------------------------------------------------- dense operators


def _dense_y(faces, kind: str, dx: float) -> np.ndarray:
    """dx² × the finite-volume second difference along y, from the face heights alone: cell
    centres (``neumann``: zero-gradient ghost; ``dirichlet_cell``: mirror ghost −u at the
    mirrored position) or the interior faces (``dirichlet_face``: wall values 0)."""
    y = np.asarray(faces)
    if kind == "dirichlet_face":
        centres = 0.5 * (y[:-1] + y[1:])
        pts, volume = y[1:-1], np.diff(centres)  # faces 2..ny; control volume centre to centre
        left, right = np.diff(y)[:-1], np.diff(y)[1:]  # face-to-face spacings below and above
    else:
        pts = 0.5 * (y[:-1] + y[1:])
        ext = np.concatenate([[-pts[0]], pts, [2 * y[-1] - pts[-1]]])
        volume, left, right = np.diff(y), np.diff(ext)[:-1], np.diff(ext)[1:]
    n = len(pts)
    a = np.zeros((n, n))
    for j in range(n):
        lo, hi = 1.0 / (volume[j] * left[j]), 1.0 / (volume[j] * right[j])
        a[j, j] -= lo + hi
        if j > 0:
            a[j, j - 1] += lo
        elif kind == "neumann":
            a[j, j] += lo
        elif kind == "dirichlet_cell":
            a[j, j] -= lo
        if j < n - 1:
            a[j, j + 1] += hi
        elif kind == "neumann":
            a[j, j] += hi
        elif kind == "dirichlet_cell":
            a[j, j] -= hi
    return dx * dx * a


def _dense_periodic(n: int) -> np.ndarray:
    a = -2.0 * np.eye(n) + np.eye(n, k=1) + np.eye(n, k=-1)
    a[0, -1] = a[-1, 0] = 1.0
    return a


def _dense_laplacian(cells, faces, kind, dx):
    ax, az = _dense_periodic(cells[0]), _dense_periodic(cells[2])
    ay = _dense_y(faces, kind, dx)
    ex, ey, ez = np.eye(cells[0]), np.eye(ay.shape[0]), np.eye(cells[2])
    return np.kron(np.kron(ax, ey), ez) + np.kron(np.kron(ex, ay), ez) + np.kron(np.kron(ex, ey), az)


@pytest.mark.parametrize("kind, component, s, c", [("neumann", None, 0.0, 1.0), ("dirichlet_cell", 0, 1.0, 0.7),
                                                    ("dirichlet_face", 1, 1.0, 0.7)])
def test_stretched_direct_solve_leaves_no_residual_of_the_dense_operator(kind, component, s, c):
    """A manufactured φ, r = (s − c dx²∇²) φ with the dense operator: the solver's φ has a
    residual at round-off (the singular Poisson problem: φ up to a constant)."""
    faces = _smooth_faces(7)
    dx = 0.15
    g = _grid(faces, dx, nxz=4)
    a = s * np.eye(4 * (7 - (kind == "dirichlet_face")) * 4) - c * _dense_laplacian(g.cells, faces, kind, dx)
    solver = TransformSolver(g.cells, ("periodic", kind, "periodic"), y_rows=ops.y_rows(g, component))
    phi = np.random.default_rng(8).standard_normal(solver.unknown_shape)
    r = (a @ phi.ravel()).reshape(phi.shape)
    x = solver.solve(r, s, c).copy()
    residual = a @ x.ravel() - r.ravel()
    assert np.max(np.abs(residual)) < 1e-12 * np.max(np.abs(r))
    shift = (x - phi).ravel()
    assert np.ptp(shift) < 1e-11 and (s == 0.0 or abs(shift[0]) < 1e-11)


def _divergence_numpy(grid, velocity):
    """The cell divergence from the face heights (numpy, independent of the kernels)."""
    nx, ny, nz = grid.cells
    u, v, w = velocity
    h = np.diff(np.array(grid.y_faces))[None, :, None]
    return ((u[2:nx + 2, 1:ny + 1, 1:nz + 1] - u[1:nx + 1, 1:ny + 1, 1:nz + 1]) / grid.dx
            + (v[1:nx + 1, 2:ny + 2, 1:nz + 1] - v[1:nx + 1, 1:ny + 1, 1:nz + 1]) / h
            + (w[1:nx + 1, 1:ny + 1, 2:nz + 2] - w[1:nx + 1, 1:ny + 1, 1:nz + 1]) / grid.dx)


def _random_flow(grid, model, seed):
    rng = np.random.default_rng(seed)
    for c in range(3):
        inner = grid.interior_slices(c)
        model.velocity[c][inner] = rng.standard_normal(model.velocity[c][inner].shape)
    ops.fill_velocity_ghosts(grid, model.velocity)


@pytest.mark.parametrize("scheme", ["explicit", "y", "factored", "all"])
def test_stretched_projection_leaves_no_divergence(scheme):
    dx, faces = _helper_faces(0)
    g = _grid(faces, dx, nxz=5)
    model = FluidModel(g, 0.01, scheme=scheme, dt_max=1e-3)
    _random_flow(g, model, 3)
    before = np.max(np.abs(_divergence_numpy(g, model.velocity)))
    assert before > 10.0
    model.time_step(1e-3)
    after = _divergence_numpy(g, model.velocity)
    assert np.max(np.abs(after)) < 1e-12 * before
    np.testing.assert_allclose(model.divergence(), after, rtol=0, atol=1e-12 * before)


@pytest.mark.parametrize("balance", ["cells", "fluid"])
def test_stretched_mass_sources_balance_by_volume(balance):
    """The listed cells keep their divergence less its volume-weighted mean (``cells``) or all of
    it, the rest then sharing −(their volume integral) evenly per volume (``fluid``)."""
    dx, faces = _helper_faces(0)
    g = _grid(faces, dx, nxz=4)
    model = FluidModel(g, 0.5, scheme="y", dt_max=0.01)
    _random_flow(g, model, 7)
    u_star = [f.copy() for f in model.velocity]
    before = _divergence_numpy(g, u_star).reshape(-1)
    volume = np.broadcast_to(np.diff(faces)[None, :, None], g.cells).reshape(-1)
    cells = np.sort(np.random.default_rng(1).choice(g.n_cells, 25, replace=False))
    model.set_mass_source_cells(cells, balance)
    model.project(u_star, 0, 0.01)
    after = _divergence_numpy(g, model.velocity).reshape(-1)
    rest = np.setdiff1d(np.arange(g.n_cells), cells)
    scale = np.abs(before).max()
    source = np.dot(volume[cells], before[cells])
    if balance == "cells":
        np.testing.assert_allclose(after[cells], before[cells] - source / volume[cells].sum(), atol=1e-10 * scale)
        np.testing.assert_allclose(after[rest], 0.0, atol=1e-10 * scale)
    else:
        np.testing.assert_allclose(after[cells], before[cells], atol=1e-10 * scale)
        np.testing.assert_allclose(after[rest], -source / volume[rest].sum(), atol=1e-10 * scale)
    assert abs(np.dot(volume, after)) < 1e-9 * scale


# ----------------------------------------------------------------------------- flows


def _max_error(model, exact):
    g = model.grid
    y = g.coordinates(0, 1)[1:g.cells[1] + 1]
    return float(np.max(np.abs(model.velocity[0][g.interior_slices(0)] - exact(y)[None, :, None])))


@pytest.mark.parametrize("scheme", ["explicit", "y", "factored", "all"])
def test_linear_couette_is_steady_to_round_off_on_any_stretched_grid(scheme):
    rng = np.random.default_rng(2)
    faces = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.3, 12))])
    faces /= faces[-1]
    g = _grid(faces, 0.1, nxz=4)
    model = FluidModel(g, 0.2, scheme=scheme, dt_max=2e-3)
    model.set_velocity([lambda x, y, z: y + 0 * x, lambda x, y, z: 0 * x, lambda x, y, z: 0 * x])
    for _ in range(20):
        model.time_step(model.stable_dt())
    assert _max_error(model, lambda y: y) < 1e-13
    assert np.max(np.abs(model.velocity[1])) < 1e-13 and np.max(np.abs(model.velocity[2])) < 1e-13
    planes = model.plane_means()
    np.testing.assert_allclose(planes["y"], 0.5 * (faces[:-1] + faces[1:]), rtol=1e-14)
    np.testing.assert_allclose(planes["eps_u"][:, 0], planes["y"], atol=1e-13)
    np.testing.assert_allclose(planes["eps_tau"][:, 0, 1], 0.2, rtol=1e-12)


def _poiseuille_error(faces, scheme):
    """Steady Poiseuille (H = 1, ν = 1, G = 8, u = 4y(1 − y)) marched from the exact profile
    to t = 1.5 (the slowest discrete mode decays by e^{−15}); max |u − exact|. The flow does
    not vary along x and z, whose spacing (0.5) only keeps the `y` scheme's explicit x and z
    terms stable; Δt follows the start-up rule of the smallest y cell up to 0.02."""
    model = FluidModel(_grid(faces, 0.5, walls=((Z, Z),) * 3), 1.0, scheme=scheme, body_force=(8.0, 0.0, 0.0))
    model.set_velocity([lambda x, y, z: 4 * y * (1 - y) + 0 * x, lambda x, y, z: 0 * x, lambda x, y, z: 0 * x])
    h_min = float(np.diff(faces).min())
    while model.time < 1.5:
        model.time_step(min(0.02, 0.5 * h_min**2 * 1.2**model.iteration))
    return _max_error(model, lambda y: 4 * y * (1 - y))


def _orders(errors):
    return [math.log2(a / b) for a, b in zip(errors, errors[1:], strict=False)]


@pytest.mark.parametrize("scheme", ["y", "factored", "all"])
def test_stretched_poiseuille_converges_at_second_order_on_a_smooth_mapping(scheme):
    errors = [_poiseuille_error(_smooth_faces(ny), scheme) for ny in (16, 32, 64)]
    print(f"poiseuille smooth {scheme}: errors {errors}, orders {_orders(errors)}")
    assert all(STEADY_BAND[0] <= p <= STEADY_BAND[1] for p in _orders(errors)), errors


@pytest.mark.parametrize("scheme", ["y", "factored", "all"])
def test_stretched_poiseuille_converges_on_the_bedload_like_stretching(scheme):
    """The ``stretched_y_faces`` family (uniform, then growing, then capped), refined with the
    growth's square root per level. It is not an exact refinement of one mapping: the cap's
    onset and the end's scale factor move by O(dx) between levels, so the band applies from
    level 1 on (levels 1–3) and the coarse pair is only required to converge
    (docs/notes/2026-12-21-stretched-grid-orders.md)."""
    errors = [_poiseuille_error(_helper_faces(level)[1], scheme) for level in range(4)]
    orders = _orders(errors)
    print(f"poiseuille helper {scheme}: errors {errors}, orders {orders}")
    assert orders[0] > 1.5
    assert all(STEADY_BAND[0] <= p <= STEADY_BAND[1] for p in orders[1:]), errors


def test_stretched_couette_start_up_converges_to_the_series():
    """Impulsive lid start (H = U = ν = 1), ν Δt/dx² = ½ at every level; max |u − series| at
    νt/H² = 0.1 on the refined stretchings."""
    errors = []
    for level in range(3):
        dx, faces = _helper_faces(level - 1)
        model = FluidModel(_grid(faces, dx), 1.0, scheme="y")
        steps = round(0.1 / (0.5 * dx * dx))
        for _ in range(steps):
            model.time_step(0.1 / steps)
        errors.append(_max_error(model, lambda y, t=model.time: couette_exact(y, t, 1.0, 1.0, 1.0)))
    orders = [math.log2(a / b) for a, b in zip(errors, errors[1:], strict=False)]
    print(f"couette start-up: errors {errors}, orders {orders}")
    assert all(TRANSIENT_BAND[0] <= p <= TRANSIENT_BAND[1] for p in orders), (errors, orders)


def _advection_error(ny):
    """Max error of the explicit operator H (ν = 0: the advection alone) over every unknown,
    against −∇·(u u) of a smooth field that meets the walls' conditions, on the smooth mapping."""
    lx = 1.0
    dx = lx / ny
    g = Grid((ny, ny, 4), dx, (True, False, True), y_faces=_smooth_faces(ny))
    model = FluidModel(g, 0.0, scheme="explicit")
    k = 2 * np.pi / lx
    # u = sin(kx) q'(y)/k, v = −cos(kx) q(y), w = 0: divergence-free, u' = 0 and v = 0 at the
    # walls; then −∂x(uu) − ∂y(uv) = −sin cos (q'² − q q'')/k and −∂x(uv) − ∂y(vv) = −q q'
    q = lambda y: y**2 * (1 - y) ** 2  # noqa: E731
    dq = lambda y: 2 * y * (1 - y) ** 2 - 2 * y**2 * (1 - y)  # noqa: E731
    d2q = lambda y: 2 * (1 - y) ** 2 - 8 * y * (1 - y) + 2 * y**2  # noqa: E731
    model.set_velocity([lambda x, y, z: np.sin(k * x) * dq(y) / k + 0 * z,
                        lambda x, y, z: -np.cos(k * x) * q(y) + 0 * z, lambda x, y, z: 0 * x])
    rhs = model.explicit_rhs(0, 1.0)
    gamma = 8.0 / 15.0
    errors = []
    hu = lambda x, y: -np.sin(k * x) * np.cos(k * x) * (dq(y) ** 2 - q(y) * d2q(y)) / k  # noqa: E731
    hv = lambda x, y: -q(y) * dq(y) + 0 * x  # noqa: E731
    for c, exact in ((0, hu), (1, hv)):
        x, y, _ = g.mesh(c)
        inner = g.interior_slices(c)
        h = (rhs[c] - model.velocity[c])[inner] / gamma
        errors.append(np.max(np.abs(h - np.broadcast_to(exact(x, y), g.shape)[inner])))
    return max(errors)


def test_stretched_advection_is_second_order_on_a_smooth_mapping():
    """−∇·(uu) of a smooth divergence-free field on 32, 64, 128 cells of a smooth mapping: the
    simple-average flux approaches second order slowly in the large cells by the top wall, so
    the study starts at 32 cells (docs/notes/2026-12-21-stretched-grid-orders.md)."""
    errors = [_advection_error(n) for n in (32, 64, 128)]
    orders = [math.log2(a / b) for a, b in zip(errors, errors[1:], strict=False)]
    print(f"advection: errors {errors}, orders {orders}")
    assert all(STEADY_BAND[0] <= p <= STEADY_BAND[1] for p in orders), (errors, orders)


@pytest.mark.parametrize("scheme", ["explicit", "y", "factored", "all"])
def test_explicit_uniform_faces_give_the_uniform_results(scheme):
    """A uniform grid given as y_faces runs the stretched code with factors equal to 1 up to
    round-off: the same flow as y_faces = None to 1e-12."""
    dx, ny = 0.1, 8
    uniform = Grid((5, ny, 4), dx, (True, False, True), LID)
    listed = Grid((5, ny, 4), dx, (True, False, True), LID, y_faces=tuple(j * dx for j in range(ny + 1)))
    models = [FluidModel(grid, 0.05, scheme=scheme, dt_max=2e-3, body_force=(0.3, 0.0, 0.0)) for grid in (uniform, listed)]
    for m in models:
        _random_flow(m.grid, m, 5)
        m.project(m.velocity, 0, 1e-3)
        for _ in range(5):
            m.time_step(m.stable_dt())
    for a, b in zip([*models[0].velocity, models[0].pressure], [*models[1].velocity, models[1].pressure], strict=True):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * np.max(np.abs(a)))
    assert models[1].kinetic_energy() == pytest.approx(models[0].kinetic_energy(), rel=1e-12)


def test_stretched_time_step_limits_use_the_smallest_spacing():
    faces = (0.0, 0.1, 0.15, 0.3, 0.5)  # a cell of 0.05 < dx = 0.1
    g = _grid(faces, 0.1, nxz=4)
    explicit = FluidModel(g, 1.0, scheme="explicit", cfl=0.5)
    assert g.min_spacing == pytest.approx(0.05)
    assert explicit.stable_dt() == pytest.approx(0.5 * 0.05**2 / 3)
    implicit = FluidModel(g, 1e-6, scheme="all", cfl=0.5)
    implicit.iteration = 300
    assert implicit.stable_dt() == pytest.approx(0.5 * 0.05 / 1.0)  # the lid speed


def test_velocity_gradient_is_exact_for_a_quadratic_profile_away_from_the_walls():
    dx, faces = _helper_faces(0)
    g = _grid(faces, dx, walls=((Z, Z),) * 3)
    model = FluidModel(g, 1.0, scheme="y")
    model.set_velocity([lambda x, y, z: y * (1 - y) + 0 * x, lambda x, y, z: 0 * x, lambda x, y, z: 0 * x])
    grad = ops.velocity_gradient(g, model.velocity)
    y = g.coordinates(None, 1)[1:-1]
    expected = np.broadcast_to((1 - 2 * y[1:-1])[None, :, None], grad[0, 1][:, 1:-1, :].shape)
    np.testing.assert_allclose(grad[0, 1][:, 1:-1, :], expected, rtol=0, atol=1e-12)
