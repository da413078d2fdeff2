"""The unresolved rung (``bedload_unresolved``, docs/unresolved.md): a settling grain at its
drag-law terminal velocity, the grain–fluid exchange conserving momentum, the steady column's
sink equal to the reaction of the grains' forces, the grain-free Couette profile (uniform and
layered viscosity), eq. (51)'s β by default, a resumed run equal bit for bit to the uninterrupted one, `bedload upscale`
reading the run file, and one-line errors for bad keys."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import interrupted_run, run_file_datasets, tiny_config

import bedload.scenes.bedload_unresolved
from bedload import build_simulation, load_config
from bedload.cli import main
from bedload.coupling import reduced_gravity
from bedload.dem.contacts import ContactLaw
from bedload.dem.particles import Particles
from bedload.dem.system import DemSystem
from bedload.dem.walls import FlatWall
from bedload.simulation import Simulation
from bedload.unresolved.column import FluidColumn
from bedload.unresolved.drag import PAPER_EXPONENT, DragLaw
from bedload.unresolved.model import UnresolvedModel
from bedload.upscaling import open_profiles

KIND = "bedload_unresolved"
"""The scene of ``tiny_config`` (conftest: the resolved scene's tiny end-to-end case)."""

def column_model(positions: np.ndarray, density_ratio: float, gravity: float, area_side: float,
                 height: float, kernel_width: float, lid: float = 0.0,
                 t_col: float = 1e-3, fluid_beta: float = 0.0) -> UnresolvedModel:
    """Unit grains at ``positions`` in a column of cells d/10, η_f = ρ_f = 1, no rough wall."""
    particles = Particles(np.ones(len(positions)), positions, density_ratio)
    g = (0.0, -gravity, 0.0)
    dem = DemSystem(particles, ContactLaw(0.7, t_col, 0.2857, 0.25),
                    gravity=reduced_gravity(g, density_ratio), period_x=area_side,
                    period_z=area_side, walls=(FlatWall(0.0, "bottom"),))
    column = FluidColumn(round(10 * height), 0.1, 1.0, 1.0, (lid, 0.0, 0.0))
    return UnresolvedModel(column, dem, DragLaw(1.0), area_side**2, kernel_width, gravity=g,
                           hydrostatic_reference=(0.0, height, 0.0), fluid_beta=fluid_beta)


def test_a_settling_grain_reaches_the_drag_law_terminal_velocity():
    r, g, side = 2.5, 1.0, 4.0
    model = column_model(np.array([[2.0, 10.0, 2.0]]), r, g, side, 20.0, kernel_width=0.0,
                         t_col=1e-2)  # no contact: a long t_col only sets the DEM step
    # without smoothing, the grain's φ at itself is its volume-weighted mean of its own
    # cross-section π(R² − s²)/A: (4/5) π R²/A in the limit Δy → 0
    phi_own = 0.8 * math.pi * 0.25 / side**2
    v_s = (r - 1.0) * g / 18.0
    v_t = v_s * (1.0 - phi_own) ** (PAPER_EXPONENT - 2.0)
    tau_p = r / 18.0 * (1.0 - phi_own) ** (PAPER_EXPONENT - 2.0)
    sim = Simulation(model, 20.0 * tau_p, 1.0)
    sim.show_progress = False
    sim.run()
    # Tolerance 2e-3, fixed before the run: the approach leaves e^−20 ≈ 2e-9 of the start; the
    # held-drag scheme's fixed point is the exact balance; the grain's φ at Δy = d/10 is below
    # (4/5)πR²/A by Δy²/12 ∫(∂_s v)²/∫v² ≈ 0.8 % of φ_own (v = its cross-section), which moves
    # (1 − φ)^2.65 by 2.65 × 0.008 × 0.039 ≈ 8e-4
    velocity = model.dem.particles.velocity[0]
    assert abs(-velocity[1] - v_t) / v_t < 2e-3, (velocity, v_t)
    assert velocity[0] == 0.0 and velocity[2] == 0.0 and not model.fluid.velocity.any()


@pytest.mark.parametrize("fluid_beta", [0.0, 1.76])
def test_the_grain_fluid_exchange_conserves_momentum(fluid_beta):
    rng = np.random.default_rng(3)
    positions = np.column_stack([np.full(6, 2.0), [1.0, 2.5, 4.0, 5.5, 7.0, 8.5],
                                 np.full(6, 2.0)])
    model = column_model(positions, 2.5, 0.0, 4.0, 10.0, kernel_width=1.0, lid=3.0,
                         fluid_beta=fluid_beta)
    model.fluid.velocity[0] = 0.3 * np.arange(100) / 100.0
    model.fluid.velocity[2] = 0.1 * np.sin(np.arange(100) / 10.0)
    p = model.dem.particles
    p.velocity[:] = rng.normal(size=(6, 3))
    model.dem.initialise_accelerations()
    cell = 16.0 * model.fluid.dy

    def momenta() -> tuple[np.ndarray, np.ndarray]:
        eps = 1.0 - model.coupling()[0]
        fluid = cell * np.sum(eps * model.fluid.velocity, axis=1)
        return fluid, np.sum(p.mass[:, None] * p.velocity, axis=0)

    dt = 0.02
    fluid_before, grains_before = momenta()
    eps = 1.0 - model.coupling()[0]  # the column's inertia is the start-of-step ε
    model.time_step(dt)
    fluid_after = cell * np.sum(eps * model.fluid.velocity, axis=1)
    grains_after = np.sum(p.mass[:, None] * p.velocity, axis=0)
    walls = model.fluid.face_stress()
    impulse = dt * 16.0 * (walls[:, -1] - walls[:, 0])
    exchanged = dt * model.force.sum(axis=0)
    for c in (0, 2):  # the column carries x and z momentum
        scale = abs(impulse[c]) + abs(exchanged[c])
        assert abs(fluid_after[c] - fluid_before[c] - (impulse[c] - exchanged[c])) < 1e-12 * scale
        assert abs(grains_after[c] - grains_before[c] - exchanged[c]) < 1e-12 * scale
        assert abs(exchanged[c]) > 1e-3 * scale  # the grains did exchange momentum


def test_the_steady_sink_is_the_reaction_of_the_grains_forces():
    """Held grains in a sheared column, stepped to steady: on every cell the stress
    divergence equals the reaction of the grains' drag, Σ_p W_jp f_p/(A Δy). A sink built
    from each cell's own velocity fails this by the momentum it moves across a grain's
    weights (decision 98)."""
    heights = np.array([0.5, 1.3, 1.6, 2.2, 2.9, 3.1, 3.8])
    positions = np.column_stack([np.linspace(0.5, 3.5, 7), heights, np.linspace(3.5, 0.5, 7)])
    model = column_model(positions, 2.5, 0.0, 4.0, 10.0, kernel_width=1.0, lid=3.0,
                         fluid_beta=1.76)
    model.grains_held = True
    for _ in range(400):  # implicit: Δt = 1 is many viscous times of a cell, a few of the column
        model.time_step(1.0)
    faces = model.fluid.face_stress()[0]
    reaction = model.projection.spread(model.force)[:, 0]
    divergence = (faces[1:] - faces[:-1]) / model.fluid.dy
    # round-off of a converged state: 1e-9 of the largest reaction, fixed before the run
    np.testing.assert_allclose(divergence, reaction, rtol=0, atol=1e-9 * np.abs(reaction).max())
    assert np.abs(reaction).max() > 1e-2  # the grains do load the fluid


def test_the_fluid_phase_viscosity_is_eq32_on_the_faces():
    """A dense layer of grains (φ up to about 0.5): η on every face is η_f (1 − φ)^−β of the
    mean φ of the two cells beside it (a wall face: of its one cell), with the β given; β = 0
    leaves the clear fluid's η_f."""
    side, beta = 4.0, 1.76
    grid = np.arange(0.5, side, 1.0)
    layer = [(x, y, z) for y in (1.0, 1.9) for x in grid for z in grid]
    positions = np.array(layer)
    model = column_model(positions, 2.5, 0.0, side, 4.0, kernel_width=1.0, fluid_beta=beta)
    phi, _ = model.coupling()
    assert 0.3 < phi.max() < 0.64  # dense enough for η to matter: (1 − 0.3)^−1.76 ≈ 1.9
    faces = np.concatenate([[phi[0]], 0.5 * (phi[1:] + phi[:-1]), [phi[-1]]])
    np.testing.assert_allclose(model.fluid.face_viscosity, (1.0 - faces) ** -beta, rtol=1e-12)
    clear = column_model(positions, 2.5, 0.0, side, 4.0, kernel_width=1.0)
    clear.coupling()
    assert np.all(clear.fluid.face_viscosity == 1.0)


def test_couette_flow_through_layered_viscosity():
    """Steady Couette flow with η piecewise constant between centres: the stress is uniform,
    τ = U / Σ h_i/η_i over the intervals (h = Δy between centres, Δy/2 at each wall), and u
    rises by τ h_i/η_i across each."""
    cells, dy, top = 30, 0.1, 2.0
    column = FluidColumn(cells, dy, 1.0, 1.0, (top, 0.0, 0.0))
    eta = 1.0 + 4.0 * np.exp(-(((np.arange(cells + 1) * dy) - 1.0) / 0.5) ** 2)
    column.face_viscosity[:] = eta
    for _ in range(200):
        column.step(1.0, np.ones(cells), np.zeros(cells), np.zeros((cells, 3)))
    spans = np.full(cells + 1, dy)
    spans[[0, -1]] = 0.5 * dy
    tau = top / np.sum(spans / eta)
    expected = np.cumsum(tau * spans / eta)[:-1]
    np.testing.assert_allclose(column.velocity[0], expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(column.face_stress()[0], tau, rtol=1e-12)


def test_the_fluid_phase_beta_defaults_to_eq51(write_config):
    """β of eq. (32) is eq. (51) with the paper's β₀ = 0.565 and a = 0.85 at r θ √Re_p."""
    body = '[scene]\nkind = "bedload_unresolved"\n[run]\nt_end = 1.0\n'
    physics = "[physics]\ndensity_ratio = 2.5\nreynolds = 1\nshields = 0.67\n"
    derived = load_config(write_config(body + physics)).derived
    assert derived["beta_fluid"] == pytest.approx(0.565 + 0.85 * (2.5 * 0.67) ** (2 / 3), rel=1e-12)
    clear = load_config(write_config(body + physics + '[unresolved]\nfluid_viscosity = "clear"\n'))
    assert clear.derived["beta_fluid"] == 0.0


def test_couette_flow_without_grains_is_linear():
    column = FluidColumn(40, 0.1, 1.0, 1.0, (2.0, 0.0, 0.0))
    for _ in range(100):  # backward Euler at Δt = L²/(16ν): each step shrinks the slowest mode
        column.step(1.0, np.ones(40), np.zeros(40), np.zeros((40, 3)))  # by 1 + π²/16
    np.testing.assert_allclose(column.velocity[0], 2.0 * column.y / column.height, rtol=0,
                               atol=1e-12)
    np.testing.assert_allclose(column.cell_stress()[0], 2.0 / column.height, rtol=1e-12)
    assert not column.velocity[1:].any()


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("unresolved")
    assert main(["run", str(tiny_config(tmp, "whole", KIND))]) == 0
    return tmp / "whole.h5"


def test_resumed_run_equals_the_uninterrupted_one(whole_run, tmp_path, monkeypatch):
    checkpoint = interrupted_run(tiny_config(tmp_path, "cut", KIND))

    def no_second_initialisation(*args) -> None:
        raise AssertionError("a resumed run repeated the initialisation")

    monkeypatch.setattr(bedload.scenes.bedload_unresolved, "initialise_unresolved",
                        no_second_initialisation)
    assert main(["run", str(tiny_config(tmp_path, "cut", KIND)), "--resume", str(checkpoint)]) == 0
    whole, cut = run_file_datasets(whole_run), run_file_datasets(tmp_path / "cut.h5")
    assert sorted(whole) == sorted(cut)
    assert len(whole["snapshots/t"]) == 7
    for key in whole:
        np.testing.assert_array_equal(cut[key], whole[key], err_msg=key)


def test_bedload_upscale_reads_the_run_file(whole_run, tmp_path, capsys):
    out = tmp_path / "profiles.h5"
    assert main(["upscale", str(whole_run), "--hg", "1.0", "--window", "0", "0.6",
                 "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    ds = open_profiles(out)
    inner = (ds.y.values > 1.0) & (ds.y.values < 3.0)  # h_g from either wall
    # φ from the grains and ε from the run file's planes are two readings of one bed; the planes
    # hold cell means, which the upscaling's kernel takes as uniform over each cell: a
    # difference of order (Δy/h_g)²/12 ≈ 1e-3 of φ's variation over h_g (0.15 % of a single
    # sphere's φ at Δy = d/10, h_g = d), hence 3e-3
    np.testing.assert_allclose(ds.phi.values[inner] + ds.eps_ibm.values[inner], 1.0, atol=3e-3)
    assert np.all(np.isfinite(ds.u_f.values)) and ds.u_f.values[-1] > ds.u_f.values[0]


@pytest.mark.parametrize("setting, message", [
    ("[unresolved]\nkernel_widht = 1.0",
     "unknown key unresolved.kernel_widht (did you mean 'kernel_width'?)"),
    ("[unresolved]\nkernel_width = 0.01", "unresolved.kernel_width = 0.01: allowed 0"),
    ("[unresolved]\nrichardson_zaki = 1.0", "unresolved.richardson_zaki"),
])
def test_a_bad_key_is_one_line(write_config, capsys, setting, message):
    path = write_config('[scene]\nkind = "bedload_unresolved"\n[run]\nt_end = 1.0\n'
                        + setting + "\n")
    assert main(["info", str(path)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"bedload: error: {path}: ") and message in line, line


def test_the_bed_is_the_resolved_scenes(tmp_path):
    """The same config and seed give the resolved scene's rough wall and loose bed, so both
    rungs settle the same bed (``settle_dry`` is the same DEM run)."""
    unresolved = build_simulation(load_config(tiny_config(tmp_path, "rung1", KIND))).model.dem
    resolved = build_simulation(load_config(tiny_config(tmp_path, "resolved"))).model.dem
    for name in ("position", "radius", "mass", "kind"):
        np.testing.assert_array_equal(getattr(unresolved.particles, name),
                                      getattr(resolved.particles, name), err_msg=name)
    np.testing.assert_array_equal(unresolved.gravity, resolved.gravity)
