"""Fluid solver unit tests: direct solvers, ghosts, projection, substep API, restart, scenes.

The convergence studies against analytic solutions are validation cases
(``bedload.validation.cases.fluid``) run by the CI's validation test.
"""

import math

import numpy as np
import pytest
from conftest import ROOT

from bedload import build_simulation
from bedload.config import loads_config
from bedload.errors import ConfigError
from bedload.fluid import operators as ops
from bedload.fluid.direct import TransformSolver
from bedload.fluid.model import FluidModel
from bedload.fluid.stepper import choose_scheme
from bedload.grid import Grid
from bedload.scenes import get_kind

pytestmark = pytest.mark.usefixtures("one_thread")
Z = (0.0, 0.0, 0.0)


def _second_difference(kind: str, n: int) -> np.ndarray:
    """Dense 1-D second difference with the closure of ``kind`` (independent of the solver)."""
    m = n - 1 if kind == "dirichlet_face" else n
    a = -2.0 * np.eye(m) + np.eye(m, k=1) + np.eye(m, k=-1)
    if kind == "periodic":
        a[0, -1] += 1.0
        a[-1, 0] += 1.0
    elif kind == "neumann":
        a[0, 0] = a[-1, -1] = -1.0
    elif kind == "dirichlet_cell":
        a[0, 0] = a[-1, -1] = -3.0
    return a


@pytest.mark.parametrize(
    "kinds",
    [
        ("periodic", "neumann", "periodic"),
        ("periodic", "dirichlet_cell", "periodic"),
        ("periodic", "dirichlet_face", "periodic"),
        ("neumann", "neumann", "neumann"),
        ("dirichlet_face", "dirichlet_cell", "dirichlet_cell"),
        ("periodic", "periodic", "periodic"),
        ("dirichlet_cell", "periodic", "neumann"),
    ],
)
@pytest.mark.parametrize("s, c", [(1.0, 0.7), (0.0, 1.0)])
def test_transform_solver_matches_dense_matrix(kinds, s, c):
    cells = (6, 5, 4)
    solver = TransformSolver(cells, kinds)
    ops1 = [_second_difference(k, n) for k, n in zip(kinds, cells, strict=False)]
    eye = [np.eye(a.shape[0]) for a in ops1]
    lap = (
        np.kron(np.kron(ops1[0], eye[1]), eye[2])
        + np.kron(np.kron(eye[0], ops1[1]), eye[2])
        + np.kron(np.kron(eye[0], eye[1]), ops1[2])
    )
    r = np.random.default_rng(1).standard_normal(solver.unknown_shape)
    if s == 0.0 and all(k in ("periodic", "neumann") for k in kinds):
        r -= r.mean()  # compatible right-hand side of the singular Poisson problem
    x = solver.solve(r, s, c)
    residual = (s * np.eye(lap.shape[0]) - c * lap) @ x.ravel() - r.ravel()
    assert np.max(np.abs(residual)) < 1e-12


def _couette_grid(n=(6, 8, 4), speed=1.0):
    return Grid(n, 0.25, (True, False, True), ((Z, Z), (Z, (speed, 0.0, 0.0)), (Z, Z)))


def test_tridiagonal_sweep_with_one_factorisation_equals_the_per_mode_sweep():
    # the physical-space path (one pivot per row, hoisted) against the per-mode path given the
    # same factorisation for every column, with wall terms and a force
    from bedload.fluid.direct import TridiagonalY

    rng = np.random.default_rng(5)
    lo, hi = np.array([1, 2, 1]), np.array([5, 9, 7])
    r, force = rng.random((6, 10, 8)), rng.random((6, 10, 8))
    one = TridiagonalY(np.zeros(1), np.zeros(1), hi[1] - lo[1], 2.0, False)
    many = TridiagonalY(np.zeros(hi[0] - lo[0]), np.zeros(hi[2] - lo[2]), hi[1] - lo[1], 2.0, False)
    x_one, x_many = np.zeros_like(r), np.zeros_like(r)
    one.solve(r, x_one, 1.0, 0.3, lo, hi, 0.2, -0.1, force, 0.5)
    many.solve(r, x_many, 1.0, 0.3, lo, hi, 0.2, -0.1, force, 0.5)
    assert np.array_equal(x_one, x_many)
    inner = (slice(1, 5), slice(2, 9), slice(1, 7))
    rows = hi[1] - lo[1]
    a = np.diag(np.full(rows, 1.0 + 0.6)) + np.diag(np.full(rows - 1, -0.3), 1) + np.diag(np.full(rows - 1, -0.3), -1)
    b = (r + 0.5 * force)[inner].copy()
    b[:, 0, :] += 0.2
    b[:, -1, :] += -0.1
    expected = np.einsum("jl,ilk->ijk", np.linalg.inv(a), b)
    assert np.allclose(x_one[inner], expected, rtol=1e-12, atol=1e-12)


def test_ghosts_mirror_the_moving_wall_and_copy_periodic_layers():
    g = _couette_grid()
    u = [np.random.default_rng(2).standard_normal(g.shape) for _ in range(3)]
    ops.fill_velocity_ghosts(g, u)
    ny = g.cells[1]
    # tangential u: the wall value (mean of ghost and first cell) is the wall speed
    np.testing.assert_allclose(0.5 * (u[0][:, ny, :] + u[0][:, ny + 1, :]), 1.0)
    np.testing.assert_allclose(0.5 * (u[0][:, 0, :] + u[0][:, 1, :]), 0.0, atol=1e-15)
    # normal v: zero on both wall faces
    assert not u[1][:, 1, :].any() and not u[1][:, ny + 1, :].any()
    # periodic x: ghost layers copy the opposite interior layers
    np.testing.assert_array_equal(u[2][0], u[2][g.cells[0]])
    np.testing.assert_array_equal(u[2][-1], u[2][1])


@pytest.mark.parametrize("scheme", ["explicit", "y", "all"])
def test_viscous_solve_can_clear_the_force_it_read(scheme):
    g = _couette_grid()
    model = FluidModel(g, 0.01, scheme=scheme, dt_max=1e-3)
    rng = np.random.default_rng(4)
    rhs = [rng.standard_normal(g.shape) for _ in range(3)]
    force = [np.zeros(g.shape) for _ in range(3)]
    for c in range(3):
        force[c][g.interior_slices(c)] = rng.standard_normal(force[c][g.interior_slices(c)].shape)
    kept = [f.copy() for f in force]
    expected = [u.copy() for u in model.viscous_solve(rhs, 1, 1e-3, kept)]
    got = model.viscous_solve(rhs, 1, 1e-3, force, clear_force=True)
    for c in range(3):
        assert np.array_equal(got[c][g.interior_slices(c)], expected[c][g.interior_slices(c)])
        assert not force[c].any()


@pytest.mark.parametrize("periodic", [(True, False, True), (False, False, False), (True, True, True)])
@pytest.mark.parametrize("scheme", ["explicit", "all"])
def test_projection_leaves_no_divergence(periodic, scheme):
    g = Grid((8, 6, 4), 0.1, periodic)
    model = FluidModel(g, 0.01, scheme=scheme, dt_max=1e-3)
    rng = np.random.default_rng(3)
    for c in range(3):
        model.velocity[c][g.interior_slices(c)] = rng.standard_normal(model.velocity[c][g.interior_slices(c)].shape)
    ops.fill_velocity_ghosts(g, model.velocity)
    assert np.max(np.abs(model.divergence())) > 1.0
    model.time_step(1e-3)
    assert np.max(np.abs(model.divergence())) * g.dx < 1e-12


def test_substep_api_reproduces_time_step_bitwise():
    def make():
        m = FluidModel(_couette_grid(), 0.5, scheme="y", dt_max=0.01)
        m.set_velocity([lambda x, y, z: np.sin(2 * np.pi * x / 1.5) * y, lambda x, y, z: 0 * x, lambda x, y, z: 0 * x])
        return m

    a, b = make(), make()
    a.time_step(0.01)
    b.begin_step()
    for k in range(3):
        rhs = b.explicit_rhs(k, 0.01)
        b.project(b.viscous_solve(rhs, k, 0.01), k, 0.01)
    b.end_step(0.01)
    for x, y in zip(a.velocity, b.velocity, strict=False):
        np.testing.assert_array_equal(x, y)
    assert a.time == b.time and a.iteration == b.iteration


def test_state_round_trip_restarts_bit_for_bit():
    def make():
        m = FluidModel(_couette_grid(), 0.2, scheme="all", cfl=0.5)
        m.set_velocity([lambda x, y, z: y + 0.1 * np.cos(2 * np.pi * z), lambda x, y, z: 0 * x, lambda x, y, z: 0 * x])
        return m

    one, two = make(), make()
    for _ in range(6):
        one.time_step(one.stable_dt())
    for _ in range(3):
        two.time_step(two.stable_dt())
    state = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in two.state().items()}
    three = make()
    three.load_state(state)
    for _ in range(3):
        three.time_step(three.stable_dt())
    for x, y in zip([*one.velocity, one.pressure], [*three.velocity, three.pressure], strict=False):
        np.testing.assert_array_equal(x, y)


def test_stable_dt_respects_cfl_viscous_limit_and_dt_max():
    g = _couette_grid(speed=2.0)
    explicit = FluidModel(g, 1.0, scheme="explicit", cfl=0.5)
    assert explicit.stable_dt() == pytest.approx(0.5 * g.dx**2 / (1.0 * 3))
    implicit = FluidModel(g, 1.0, scheme="all", cfl=0.5, dt_max=10.0)
    # the first step of a start: ν Δt/Δx² = ½, growing ×1.2 per step (startup_dt_limit)
    assert implicit.stable_dt() == pytest.approx(min(0.5 * g.dx / 2.0, 0.5 * g.dx**2))
    implicit.iteration = 100  # once started, the wall speed sets the CFL
    assert implicit.stable_dt() == pytest.approx(0.5 * g.dx / 2.0)
    capped = FluidModel(g, 1.0, scheme="all", dt_max=1e-4)
    assert capped.stable_dt() == 1e-4


def test_scheme_choice_follows_the_viscous_limit():
    g = Grid((40, 200, 40), 0.1, (True, False, True))
    assert choose_scheme(g, 10.0, 10.0, 0.5, math.inf) == "all"  # Re_p = 0.1
    assert choose_scheme(g, 1.0, 10.0, 0.5, math.inf) == "y"  # Re_p = 1
    assert choose_scheme(g, 0.1, 10.0, 0.5, math.inf) == "explicit"  # Re_p = 10
    periodic = Grid((8, 8, 8), 0.1, (True, True, True))
    assert choose_scheme(periodic, 10.0, 1.0, 0.5, math.inf) in ("explicit", "all")


def test_health_reports_nan():
    model = FluidModel(Grid((4, 4, 4), 0.25, (True,) * 3), 0.1)
    assert model.health() is None
    model.velocity[1][2, 2, 2] = np.nan
    assert "not finite" in model.health()


def test_plane_means_of_linear_couette_profile():
    g = _couette_grid(n=(4, 10, 4))
    model = FluidModel(g, 0.3, scheme="y")
    ly = g.box[1]
    model.set_velocity([lambda x, y, z: y / ly + 0 * x, lambda x, y, z: 0 * x, lambda x, y, z: 0 * x])
    planes = model.plane_means()
    np.testing.assert_allclose(planes["eps_u"][:, 0], planes["y"] / ly, atol=1e-14)
    np.testing.assert_allclose(planes["eps_tau"][:, 0, 1], 0.3 / ly, rtol=1e-12)
    np.testing.assert_allclose(planes["eps_uu"][:, 0, 0], (planes["y"] / ly) ** 2, atol=1e-14)
    assert planes["eps"].shape == (10,) and np.all(planes["eps"] == 1.0)


SCENE = """
[scene]
kind = "couette"
[grid]
cells = [4, 8, 4]
box = [0.5, 1.0, 0.5]
[fluid]
viscosity = 1.0
[couette]
wall_speed = 1.0
[run]
t_end = 0.02
dt_max = 0.005
threads = 1
"""


def _scene(tmp_path, extra=""):
    text = SCENE.replace("threads = 1", f'threads = 1\noutput = "{tmp_path / "run.h5"}"{extra}')
    return loads_config(text)


def test_couette_scene_writes_a_run_file(tmp_path):
    from bedload.io.runfile import open_run

    config = _scene(tmp_path, "\nsnapshot_interval = 0.01")
    sim = get_kind("couette").build_simulation(config)
    sim.run()
    assert sim.model.time == pytest.approx(0.02)
    assert config.derived["reynolds"] == pytest.approx(1.0)
    with open_run(tmp_path / "run.h5") as run:
        series = run.series
        assert series["t"][-1] == pytest.approx(0.02)
        assert np.all(series["max_divergence"] < 1e-10)
        times = run.snapshot_times  # the first step at or after each scheduled time
        assert len(times) == 3 and times[0] == 0.0 and 0.01 <= times[1] < 0.015
        assert run.snapshot(2)["planes/eps_u"].shape == (8, 3)
        assert run.geometry["wall_velocity_top"][0] == 1.0


def test_couette_scene_writes_fields_in_x_fastest_order(tmp_path):
    """The stored (z, y, x) velocity transposed back equals the cell-centred velocity and its
    x–z means equal ``planes/eps_u`` (fluid only, α = 0); an XDMF file sits beside the run file."""
    from bedload.fluid import operators as ops
    from bedload.io.runfile import open_run

    config = _scene(tmp_path, "\nsnapshot_interval = 0.01\nfields_interval = 0.01")
    config = config.replace(grid={"cells": [4, 8, 2], "box": [0.5, 1.0, 0.25]})  # nx != nz
    sim = get_kind("couette").build_simulation(config)
    sim.run()
    with open_run(tmp_path / "run.h5") as run:
        np.testing.assert_array_equal(run.field_times, run.snapshot_times)
        last = run.fields(-1)
        assert last["velocity"].shape == (2, 8, 4, 3) and "alpha" not in last
        eps_u = last["velocity"].mean(axis=(0, 2))
        np.testing.assert_allclose(eps_u, run.snapshot(-1)["planes/eps_u"], rtol=0, atol=1e-15)
    ops.fill_velocity_ghosts(sim.model.grid, sim.model.velocity)
    centred = ops.cell_centred(sim.model.grid, sim.model.velocity)
    for c in range(3):
        np.testing.assert_array_equal(last["velocity"][..., c].transpose(2, 1, 0), centred[c])
    assert (tmp_path / "run.xdmf").read_text().count("<Time ") == 3


def test_couette_scene_resumes_bit_for_bit(tmp_path):
    config = _scene(tmp_path, "\ncheckpoint_interval = 0.01")
    whole = get_kind("couette").build_simulation(config)
    whole.run()
    other = config.replace(run={"output": str(tmp_path / "b.h5")})
    part = get_kind("couette").build_simulation(other)
    part.max_iterations = whole.model.iteration // 2
    part.run()
    part.write_checkpoint()  # flushes the buffered series first (before_checkpoint)
    rest = get_kind("couette").build_simulation(other)
    rest.run(resume=tmp_path / "b.chk.h5")
    assert rest.model.iteration == whole.model.iteration
    for a, b in zip(whole.model.velocity, rest.model.velocity, strict=False):
        np.testing.assert_array_equal(a, b)
    from bedload.io.runfile import open_run

    with open_run(tmp_path / "run.h5") as one, open_run(tmp_path / "b.h5") as two:
        for name in ("t", "kinetic_energy"):
            np.testing.assert_array_equal(one.series[name], two.series[name])


def _held_open(path) -> bool:
    """Whether this process holds ``path`` open through HDF5 (by inode: a run file is created
    under a temporary name, which its open handle keeps)."""
    import os

    import h5py

    inode = os.stat(path).st_ino
    return any(os.fstat(f.get_vfd_handle()).st_ino == inode
               for f in h5py.h5f.get_obj_ids(types=h5py.h5f.OBJ_FILE))


def test_a_blowup_leaves_a_closed_readable_run_file_and_its_checkpoint(tmp_path):
    """The run file belongs to the loop: a run that ends by an exception has its file closed
    with every entry written so far, and the last good checkpoint is kept."""
    from bedload.errors import SimulationBlowup
    from bedload.io.checkpoint import load_checkpoint
    from bedload.io.runfile import open_run
    from bedload.simulation import Schedule

    sim = get_kind("couette").build_simulation(_scene(tmp_path, "\ncheckpoint_interval = 0.01"))
    healthy = []

    def spoil(s) -> None:  # a NaN in the fluid once past t = 0.013: the next step blows up
        healthy.append(s.model.time)
        if s.model.time > 0.013:
            s.model.velocity[0][2, 3, 2] = math.nan

    sim.add_callback("spoil", Schedule(every=1), spoil)
    with pytest.raises(SimulationBlowup, match="last good checkpoint kept at"):
        sim.run()
    assert not _held_open(tmp_path / "run.h5")
    with open_run(tmp_path / "run.h5") as run:
        # every step's row, those still buffered at the blow-up (after the checkpoint) too
        np.testing.assert_array_equal(run.series["t"], healthy)
        assert len(run.snapshot_times) == 0  # no final snapshot: the run did not finish
    checkpoint = load_checkpoint(sim.last_good_checkpoint)
    assert checkpoint["simulation"]["time"] == pytest.approx(0.01)
    assert checkpoint["simulation"]["time"] < healthy[-1]


def test_non_uniform_grid_is_a_config_error():
    with pytest.raises(ConfigError, match="uniform"):
        loads_config(SCENE.replace("box = [0.5, 1.0, 0.5]", "box = [0.6, 1.0, 0.5]"))


def test_unknown_viscous_scheme_is_a_config_error():
    with pytest.raises(ConfigError, match="fluid.viscous"):
        loads_config(SCENE.replace("viscosity = 1.0", 'viscosity = 1.0\nviscous = "adi"'))


def test_y_scheme_needs_walls():
    g = Grid((4, 4, 4), 0.25, (True,) * 3)
    with pytest.raises(ConfigError, match="walls in y"):
        FluidModel(g, 0.1, scheme="y")


@pytest.mark.parametrize("name", ["fluid_taylor_green", "fluid_couette", "fluid_poiseuille", "fluid_cavity"])
def test_validation_configs_build_and_step(name, tmp_path):

    from bedload.config import load_config

    path = ROOT / "configs" / "validation" / f"{name}.toml"
    config = load_config(path)
    config = config.replace(run={"output": str(tmp_path / "run.h5"), "threads": 1})
    sim = get_kind(config.kind).build_simulation(config)
    sim.max_iterations = 3
    sim.run()
    assert sim.model.iteration == 3
    assert sim.model.health() is None
    assert np.max(np.abs(sim.model.divergence())) * sim.model.grid.dx < 1e-12


@pytest.mark.parametrize("viscosity", [10.0, 0.1])
def test_couette_start_up_is_accurate_at_the_default_time_step(viscosity):
    """Impulsive lid start, 80 cells across H = 1, U = 1, the default Δt rule: at ν = 10 the
    CFL alone would give ν Δt/Δy² ≈ 400 and Crank–Nicolson's stiff modes ring (1.5 U next to
    the lid); the start-up ramp keeps |u − exact| ≤ 1e-3 U from ν t/H² = 0.01 on."""
    from bedload.validation.cases.fluid import couette_exact

    cells = 80
    config = loads_config(f"""
[scene]
kind = "couette"
[grid]
cells = [4, {cells}, 4]
box = [{4 / cells}, 1.0, {4 / cells}]
[fluid]
viscosity = {viscosity}
[couette]
wall_speed = 1.0
[run]
t_end = {0.2 / viscosity}
output = "unused.h5"
""")
    sim = build_simulation(config)
    model = sim.model
    y = (np.arange(cells) + 0.5) / cells
    worst = 0.0
    while model.time < sim.stop_time * (1 - 1e-12):
        model.time_step(sim.next_dt())
        if viscosity * model.time >= 0.01:
            u = model.velocity[0][1, 1:cells + 1, 1]
            worst = max(worst, float(np.max(np.abs(u - couette_exact(y, model.time, 1.0, 1.0,
                                                                        viscosity)))))
    assert model.scheme == "all" and worst <= 1e-3


def test_periodic_sweep_solves_the_cyclic_system():
    from bedload.fluid.direct import PeriodicSweep

    rng = np.random.default_rng(3)
    n, c = 7, 0.37
    cyclic = (1 + 2 * c) * np.eye(n) - c * (np.eye(n, k=1) + np.eye(n, k=-1))
    cyclic[0, -1] = cyclic[-1, 0] = -c
    x = rng.standard_normal((n + 2, 5, 6))
    r = x.copy()
    lo, hi = np.array([1, 1, 1]), np.array([n + 1, 4, 5])
    PeriodicSweep(0, n).solve(x, c, lo, hi)
    expected = np.linalg.solve(cyclic, r[1:n + 1, 1:4, 1:5].reshape(n, -1)).reshape(n, 3, 4)
    np.testing.assert_allclose(x[1:n + 1, 1:4, 1:5], expected, atol=1e-13)
    assert np.array_equal(x[0], r[0]) and np.array_equal(x[:, 4], r[:, 4])  # outside untouched
    x = rng.standard_normal((5, 6, n + 2))
    r, base = x.copy(), rng.standard_normal(x.shape)
    lo, hi = np.array([1, 1, 1]), np.array([4, 5, n + 1])
    PeriodicSweep(2, n).solve(x, c, lo, hi, base=base)
    expected = np.linalg.solve(cyclic, np.moveaxis(r[1:4, 1:5, 1:n + 1], 2, 0).reshape(n, -1))
    np.testing.assert_allclose(x[1:4, 1:5, 1:n + 1] - base[1:4, 1:5, 1:n + 1],
                               np.moveaxis(expected.reshape(n, 3, 4), 0, 2), atol=1e-13)


def test_periodic_x_sweep_sums_its_right_hand_side_and_clears_the_force():
    from bedload.fluid.direct import PeriodicSweep

    rng = np.random.default_rng(4)
    n, c = 6, 0.21
    shape = (n + 2, 5, 7)
    lo, hi = np.array([1, 1, 1]), np.array([n + 1, 4, 6])
    rhs, force, shift = (rng.standard_normal(shape) for _ in range(3))
    summed = rhs + 0.3 * force + shift
    expected = summed.copy()
    PeriodicSweep(0, n).solve(expected, c, lo, hi)
    x = np.zeros(shape)
    PeriodicSweep(0, n).solve(x, c, lo, hi, rhs=rhs, force=force, force_coef=0.3, shift=shift,
                              clear_force=True)
    inner = (slice(1, n + 1), slice(1, 4), slice(1, 6))
    np.testing.assert_allclose(x[inner], expected[inner], rtol=0, atol=1e-13)
    assert not force[inner].any() and force[0].any()  # cleared over the unknowns only


def test_fused_y_and_z_sweeps_equal_the_two_sweeps_one_after_the_other():
    from bedload.fluid import _kernels as K
    from bedload.fluid.direct import END_CODE, PeriodicSweep, TridiagonalY

    rng = np.random.default_rng(5)
    c = 0.4
    for kind in ("dirichlet_cell", "dirichlet_face"):
        lo = np.array([1, 2 if kind == "dirichlet_face" else 1, 1])
        hi = np.array([4, 9, 7])
        x, base = rng.standard_normal((5, 10, 8)), rng.standard_normal((5, 10, 8))
        y_sweep = TridiagonalY(np.zeros(1), np.zeros(1), int(hi[1] - lo[1]), END_CODE[kind], False)
        z_sweep = PeriodicSweep(2, int(hi[2] - lo[2]))
        expected = x.copy()
        y_sweep.solve(expected, expected, 1.0, c, lo, hi)
        z_sweep.solve(expected, c, lo, hi, base=base)
        cp_y, inv_y, lower_y = y_sweep.factors(1.0, c)
        cp_z, inv_z, z, ratio, weight = z_sweep.factors(c)
        K.factored_yz_sweeps(x=x, base=base, lo=lo, hi=hi, cp_y=cp_y[0, :, 0], inv_y=inv_y[0, :, 0],
                             lower_y=lower_y, cp_z=cp_z, inv_z=inv_z, off_z=-c, z=z, ratio=ratio,
                             weight=weight)
        np.testing.assert_allclose(x, expected, rtol=0, atol=1e-14)


def test_factored_scheme_needs_periodic_x_and_z_and_walls_in_y():
    with pytest.raises(ConfigError, match="periodic x and z and walls in y"):
        FluidModel(Grid((4, 4, 4), 0.25, (True,) * 3), 0.1, scheme="factored")
    walled_x = Grid((4, 4, 4), 0.25, (False, False, True))
    with pytest.raises(ConfigError, match="periodic x and z and walls in y"):
        FluidModel(walled_x, 0.1, scheme="factored")


@pytest.mark.parametrize("balance", ["cells", "fluid"])
def test_mass_source_cells_keep_their_divergence_and_the_rest_balances_it(balance):
    """``set_mass_source_cells``: the listed cells keep the divergence of u* (less its mean over
    them with ``cells``, whole with ``fluid``) and every other cell ends with the same
    divergence (zero with ``cells``, minus the listed cells' sum shared evenly with ``fluid``),
    so that the box's total stays zero."""
    grid = _couette_grid()
    model = FluidModel(grid, 0.5, scheme="y", dt_max=0.01)
    rng = np.random.default_rng(7)
    u_star = [grid.zeros() for _ in range(3)]
    for c in range(3):
        u_star[c][grid.interior_slices(c)] = rng.standard_normal(u_star[c][grid.interior_slices(c)].shape)
    ops.fill_wall_faces(grid, u_star)
    before = ops.divergence(grid, u_star).reshape(-1)
    cells = np.sort(rng.choice(grid.n_cells, 20, replace=False))
    model.set_mass_source_cells(cells, balance)
    model.project(u_star, 0, 0.01)
    after = model.divergence().reshape(-1)
    rest = np.setdiff1d(np.arange(grid.n_cells), cells)
    scale = np.abs(before).max()
    if balance == "cells":
        np.testing.assert_allclose(after[cells], before[cells] - before[cells].mean(), atol=1e-10 * scale)
        np.testing.assert_allclose(after[rest], 0.0, atol=1e-10 * scale)
    else:
        np.testing.assert_allclose(after[cells], before[cells], atol=1e-10 * scale)
        np.testing.assert_allclose(after[rest], -before[cells].sum() / rest.size, atol=1e-10 * scale)
    assert abs(after.sum()) < 1e-9 * scale
