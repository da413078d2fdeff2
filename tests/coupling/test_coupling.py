"""Tests of the coupled IBM-DEM loop: exact restart, force balance, refusal of bad states."""

import inspect
import math
import re

import numpy as np
import pytest
from conftest import ROOT, advance, restarted_state_matches

from bedload.coupling import CoupledModel, CouplingParameters
from bedload.errors import ConfigError
from bedload.grid import Grid
from bedload.scenes._ibm_common import coupled_model


def two_settling_spheres():
    grid = Grid((12, 16, 12), 1.0 / 4, (True, False, True))
    positions = np.array([[1.5, 2.6, 1.5], [1.45, 1.3, 1.6]])
    return coupled_model(grid, 0.5, CouplingParameters(), [1.0, 0.9], positions, ["free", "free"],
                         density_ratio=2.0, gravity=(0.0, -1.0, 0.0), walls_y=True)


def test_restart_is_bit_for_bit(tmp_path):
    straight, _ = restarted_state_matches(two_settling_spheres, tmp_path / "c.h5")
    assert straight.dem.particles.velocity[0, 1] < 0.0  # the spheres did fall


def test_fixed_sphere_force_balances_body_force():
    """Steady flow through a periodic array: the IBM force equals the body force on the cell."""
    n = 10
    grid = Grid((n, n, n), 1.0 / n, (True, True, True))
    model = coupled_model(grid, 1.0, CouplingParameters(), [0.5], np.full((1, 3), 0.5), ["fixed"],
                          body_force=(1.0, 0.0, 0.0))
    advance(model, 150, dt=0.5 / n**2)
    assert model.loads.force[0, 0] == pytest.approx(1.0, rel=5e-3)
    assert abs(model.loads.force[0, 1:]).max() < 1e-8
    assert abs(model.loads.torque[0]).max() < 1e-8


def test_prescribed_rotation_torque_opposes_rotation():
    grid = Grid((12, 12, 12), 1.0 / 4, (True, True, True))
    model = coupled_model(grid, 1.0, CouplingParameters(), [1.0], np.full((1, 3), 1.5), ["prescribed"],
                          omega=np.array([[0.0, 0.0, 1.0]]))
    advance(model, 20, dt=0.5 / 16)
    torque = model.loads.torque[0]
    assert torque[2] < 0 and abs(torque[:2]).max() < 1e-6 * abs(torque[2])
    # Stokes: 8π η a³ ω = π; the coarse grid (d/Δx = 4) is within 25 %
    assert -torque[2] == pytest.approx(math.pi, rel=0.25)
    assert np.array_equal(model.dem.particles.position, np.full((1, 3), 1.5))


def test_nan_state_is_reported():
    model = two_settling_spheres()
    advance(model, 1)
    assert model.health() is None
    model.dem.particles.velocity[0, 0] = np.nan
    assert "not finite" in model.health()


def test_known_unstable_density_ratio_is_refused():
    from bedload.errors import ConfigError

    grid = Grid((8, 8, 8), 1.0 / 2, (True, False, True))
    with pytest.raises(ConfigError, match="density ratio"):
        coupled_model(grid, 0.5, CouplingParameters(), [1.0], np.full((1, 3), 2.0), ["free"],
                      density_ratio=0.1, gravity=(0.0, -1.0, 0.0), walls_y=True)


def test_snapshot_planes_hold_the_fluid_fraction():
    model = two_settling_spheres()
    advance(model, 1)
    snap = model.snapshot()
    grid = model.fluid.grid
    solid = model.ibm.alpha[3][1:-1, 1:-1, 1:-1].sum() * grid.dx**3
    area = grid.box[0] * grid.box[2]
    assert np.sum(snap["planes/eps"]) * grid.dx * area == pytest.approx(np.prod(grid.box) - solid)
    assert snap["particles/stresslet"].shape == (2, 3, 3)
    assert snap["planes/eps"].min() < 1.0


def test_lubrication_slows_an_approach_to_the_wall():
    def approach(lubrication):
        grid = Grid((8, 12, 8), 1.0 / 4, (True, False, True))
        model = coupled_model(grid, 0.5, CouplingParameters(lubrication=lubrication), [1.0],
                              np.array([[1.0, 0.58, 1.0]]), ["free"], density_ratio=2.0,
                              velocity=np.array([[0.0, -1.0, 0.0]]), walls_y=True)
        advance(model, 2, dt=0.01)
        return model.dem.particles.velocity[0, 1]

    assert approach(True) > approach(False)


def test_the_loop_drawn_in_docs_coupling_calls_the_fluid_as_the_code_does():
    drawing = (ROOT / "docs" / "coupling.md").read_text(encoding="utf-8").split("```")[1]
    calls = re.compile(r"fluid\.(\w+)\(")
    assert calls.findall(drawing) == calls.findall(inspect.getsource(CoupledModel.time_step))


def test_the_pressure_only_stresslet_leaves_out_the_shells_viscous_stress():
    """``stresslet_inner = "pressure"``: the reported stresslet less ∫α_p η(∇u + ∇uᵀ) dv. In a
    linear shear u = Γ̇ y the difference is V_α η Γ̇ (e_x e_y + e_y e_x), V_α = Σ α_p h³; the
    isotropic part (the pressure) is the same in both."""
    n, shear, eta = 16, 0.7, 0.3
    grid = Grid((n, n, n), 1.0 / 4, (True, False, True))
    model = coupled_model(grid, eta, CouplingParameters(), [1.0], np.array([[2.0, 2.0, 2.0]]),
                          ["fixed"], walls_y=True)
    model.place_markers()
    u = model.fluid.velocity[0]  # x faces, ghost layers included: y at the cell centres
    y = (np.arange(u.shape[1]) - (u.shape[1] - n) // 2 + 0.5) * grid.dx
    u[...] = shear * y[None, :, None]
    difference = model.stresslets("stress") - model.stresslets("pressure")
    volume = model.ibm.alpha[3].sum() * grid.dx**3
    expected = np.zeros((3, 3))
    expected[0, 1] = expected[1, 0] = volume * eta * shear
    assert np.allclose(difference[0], expected, rtol=1e-10, atol=1e-12)
    with pytest.raises(ConfigError, match="stresslet_inner"):
        CouplingParameters(stresslet_inner="viscous")


def test_a_snapshot_lists_the_lubrication_between_grains_as_contacts():
    """With lubrication on, two close grains that are not touching appear in the snapshot's
    contact list and contact moment (the particle stress of the upscaling reads them)."""
    grid = Grid((12, 16, 12), 1.0 / 4, (True, False, True))
    positions = np.array([[1.5, 2.0, 1.5], [1.5, 3.05, 1.5]])  # gap 0.05 d
    velocities = np.array([[0.0, 0.2, 0.0], [0.0, -0.2, 0.0]])
    snapshots = []
    for lubrication in (False, True):
        model = coupled_model(grid, 0.5, CouplingParameters(lubrication=lubrication), [1.0, 1.0],
                              positions, ["free", "free"], density_ratio=2.0,
                              gravity=(0.0, -1.0, 0.0), walls_y=True, velocity=velocities)
        snapshots.append(model.snapshot())
    dry, wet = snapshots
    assert dry["contacts/pairs"].shape[0] == 0 and not dry["particles/contact_moment"].any()
    assert wet["contacts/pairs"].tolist() == [[0, 1]]
    assert wet["contacts/force"][0, 1] < 0.0  # the approach is resisted
    assert wet["particles/contact_moment"][0, 1, 1] < 0.0
