"""Unit tests of the soft-sphere DEM (bedload.dem); the physics verification lives in the
validation cases (bedload.validation.cases.dem), run in CI in their quick forms."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from bedload.dem import packing, setups
from bedload.dem._kernels import FIXED, FREE, PRESCRIBED
from bedload.dem.contacts import ContactLaw
from bedload.dem.particles import Particles
from bedload.dem.system import DemSystem
from bedload.errors import ConfigError

LAW = ContactLaw(restitution=0.7, t_col=1e-2, kt_ratio=0.2857, friction=0.25)


def test_contact_law_coefficients() -> None:
    law = ContactLaw(restitution=0.5, t_col=2e-3)
    ln_e = math.log(0.5)
    assert law.kn_per_mass == pytest.approx((math.pi**2 + ln_e**2) / 4e-6, rel=1e-15)
    assert law.cn_per_mass == pytest.approx(-2 * ln_e / 2e-3, rel=1e-15)
    assert law.dt() == pytest.approx(4e-5)
    with pytest.raises(ConfigError):
        ContactLaw(restitution=1.5)
    with pytest.raises(ConfigError):
        ContactLaw(t_col=0.0)


def _brute_force_pairs(pos: np.ndarray, radius: np.ndarray, kind: np.ndarray, period: float,
                       gap: float) -> set[tuple[int, int]]:
    out = set()
    n = pos.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            if kind[i] != FREE and kind[j] != FREE:
                continue
            d = pos[j] - pos[i]
            d[[0, 2]] -= period * np.round(d[[0, 2]] / period)
            if np.linalg.norm(d) < radius[i] + radius[j] + gap:
                out.add((i, j))
    return out


def test_neighbour_list_is_complete_and_never_misses_a_contact() -> None:
    rng = np.random.default_rng(3)
    system = packing.loose_bed(80, 4.0, 4.0, LAW, 2.5, rng, solid_fraction=0.3)
    p, nb = system.particles, system.neighbours
    listed = set(zip(nb.i[: nb.count[0]].tolist(), nb.j[: nb.count[0]].tolist(), strict=False))
    assert listed == _brute_force_pairs(p.position, p.radius, p.kind, 4.0, nb.skin)
    # move every grain by just under half the skin: every pair now closer than contact
    # distance must already be listed (the rebuild rule's guarantee)
    step = rng.normal(size=p.position.shape)
    step *= 0.499 * nb.skin / np.linalg.norm(step, axis=1, keepdims=True)
    moved = p.position + np.where(p.kind[:, None] == FREE, step, 0.0)
    assert _brute_force_pairs(moved, p.radius, p.kind, 4.0, 0.0) <= listed


def test_fall_and_rebuild_keep_every_contact() -> None:
    system = packing.loose_bed(60, 4.0, 4.0, LAW, 2.5, np.random.default_rng(5))
    system.advance(4.0)
    assert system.counters[1] > 1
    p, nb = system.particles, system.neighbours
    listed = set(zip(nb.i[: nb.count[0]].tolist(), nb.j[: nb.count[0]].tolist(), strict=False))
    wrapped = p.position.copy()
    wrapped[:, [0, 2]] %= 4.0
    assert _brute_force_pairs(wrapped, p.radius, p.kind, 4.0, 0.0) <= listed


def test_step_rejects_too_long_steps_and_advance_takes_a_remainder() -> None:
    system = setups.grain_wall(1.0, 1.0, LAW)
    with pytest.raises(ValueError):
        system.step(1.5 * system.dt_dem)
    steps = system.advance(10.5 * system.dt_dem)
    assert steps == 11
    assert system.time == pytest.approx(10.5 * system.dt_dem, rel=1e-12)


def test_remainder_steps_keep_the_solution_accurate() -> None:
    # a grain pressed on a wall oscillates; uneven steps (Gear history in physical
    # derivatives, i.e. rescaled) must follow the same solution as even ones
    def pressed() -> DemSystem:
        system = setups.grain_on_plane(1.0, 0.0, LAW, gravity=1.0)
        system.particles.position[0, 1] -= 1.0 / LAW.kn_per_mass
        system.initialise_accelerations()
        return system

    even, uneven = pressed(), pressed()
    even.run_steps(50)
    for _ in range(20):
        uneven.advance(2.5 * uneven.dt_dem)  # 2 full steps and one half step
    assert uneven.time == pytest.approx(even.time, rel=1e-12)
    static = 1.0 / LAW.kn_per_mass
    assert abs(uneven.particles.position[0, 1] - even.particles.position[0, 1]) < 1e-3 * static


def test_external_force_and_torque_coupling_hook() -> None:
    particles = Particles(np.array([1.0]), np.array([[0.0, 5.0, 0.0]]), 2.5)
    system = DemSystem(particles, LAW, gravity=(0.0, -1.0, 0.0))
    mass, inertia = particles.mass[0], particles.inertia[0]
    force = np.array([[0.0, mass * 1.0, 0.0]])  # balances gravity
    torque = np.array([[0.0, 0.0, 2.0]])
    system.advance(0.1, force, torque)
    assert np.allclose(particles.velocity, 0.0, atol=1e-14)
    assert particles.omega[0, 2] == pytest.approx(2.0 / inertia * 0.1, rel=1e-10)
    with pytest.raises(ValueError):
        system.step(None, np.zeros((2, 3)))


def test_prescribed_grain_moves_at_its_velocity_and_pushes() -> None:
    particles = Particles(np.array([1.0, 1.0]), np.array([[0.0, 0, 0], [1.01, 0, 0]]), 2.5,
                          kind=np.array([PRESCRIBED, FREE]))
    particles.velocity[0, 0] = 0.5
    system = DemSystem(particles, LAW, gravity=(0.0, 0.0, 0.0))
    system.advance(0.2)
    assert particles.position[0, 0] == pytest.approx(0.1, rel=1e-9)
    assert particles.velocity[0, 0] == 0.5
    # hit by an infinitely heavy grain: rebounds at (1 + e) times its speed
    assert particles.velocity[1, 0] == pytest.approx(0.5 * (1 + LAW.restitution), rel=5e-3)


def test_fixed_grains_never_move() -> None:
    system = packing.loose_bed(30, 4.0, 4.0, LAW, 2.5, np.random.default_rng(2))
    p = system.particles
    fixed = p.kind == FIXED
    before = p.position[fixed].copy()
    system.advance(3.0)
    assert np.array_equal(p.position[fixed], before)


def test_state_round_trip_is_exact() -> None:
    system = packing.loose_bed(40, 4.0, 4.0, LAW, 2.5, np.random.default_rng(4))
    system.advance(3.0)
    state = copy.deepcopy(system.state())
    other = packing.loose_bed(40, 4.0, 4.0, LAW, 2.5, np.random.default_rng(4))
    other.load_state(state)
    system.run_steps(300)
    other.run_steps(300)
    for name in ("position", "velocity", "omega", "acceleration", "jerk"):
        assert np.array_equal(getattr(system.particles, name), getattr(other.particles, name))
    assert np.array_equal(system.neighbours.hist, other.neighbours.hist)


def test_contact_moment_sums_to_the_pair_virial() -> None:
    system = packing.loose_bed(60, 4.0, 4.0, LAW, 2.5, np.random.default_rng(6))
    system.advance(5.0)
    moment, contacts = system.contact_moment()
    pairs, force, branch = contacts["pairs"], contacts["force"], contacts["branch"]
    grain = pairs[:, 1] >= 0
    assert grain.sum() > 20
    # per pair, f_i (x) (a_i n) + (-f_i) (x) (-a_j n) = f_i (x) (x_j - x_i) (common contact
    # point, a_i + a_j = |x_j - x_i|); a wall contact adds f (x) (centre to contact point)
    virial = np.einsum("ma,mb->ab", force[grain], branch[grain])
    virial += np.einsum("ma,mb->ab", force[~grain], branch[~grain])
    assert np.allclose(moment.sum(axis=0), virial, rtol=1e-10, atol=1e-12)
    # the antisymmetric part of a grain's moment is its contact torque (same state, dt = 0)
    system._forces(0.0, system._zero, system._zero)
    p = system.particles
    free = np.nonzero(p.kind == FREE)[0]
    torque = system.torque[free]
    from_moment = np.stack([moment[free, 2, 1] - moment[free, 1, 2],
                            moment[free, 0, 2] - moment[free, 2, 0],
                            moment[free, 1, 0] - moment[free, 0, 1]], axis=1)
    assert np.allclose(from_moment, torque, rtol=1e-10, atol=1e-12 * np.abs(torque).max())


def test_polydisperse_diameters_and_rough_wall() -> None:
    rng = np.random.default_rng(1)
    d = packing.polydisperse_diameters(1000, 1.0, 0.05, rng)
    assert d.mean() == pytest.approx(1.0, rel=1e-14)
    assert d.min() > 0.94 and d.max() < 1.06
    wall_d, wall_pos = packing.rough_wall(4.0, 4.0, 1.0, 0.05, rng)
    assert len(wall_d) == round(0.75 * 16 / (math.pi / 4))
    assert np.all(wall_pos[:, 1] == 0.0)
    sep = wall_pos[None, :, [0, 2]] - wall_pos[:, None, [0, 2]]
    sep -= 4.0 * np.round(sep / 4.0)
    dist = np.linalg.norm(sep, axis=2) + np.eye(len(wall_d)) * 10
    assert np.all(dist >= 0.5 * (wall_d[:, None] + wall_d[None, :]) - 1e-12)


def test_box_shorter_than_twice_the_cutoff_is_refused() -> None:
    particles = Particles(np.array([1.0]), np.zeros((1, 3)), 2.5)
    with pytest.raises(ConfigError):
        DemSystem(particles, LAW, period_x=1.5)


def test_hold_and_release_a_bed() -> None:
    system = packing.loose_bed(40, 4.0, 4.0, LAW, 2.5, np.random.default_rng(8))
    system.advance(5.0)
    kinds = system.particles.kind.copy()
    held = kinds.copy()
    held[held == FREE] = FIXED
    system.set_kind(held)
    before = system.particles.position.copy()
    system.advance(0.5)
    assert np.array_equal(system.particles.position, before)
    system.set_kind(kinds)
    listed = set(zip(system.neighbours.i[: system.neighbours.count[0]].tolist(),
                     system.neighbours.j[: system.neighbours.count[0]].tolist(), strict=False))
    p = system.particles
    assert _brute_force_pairs(p.position, p.radius, p.kind, 4.0, 0.0) <= listed
    system.advance(0.5)
    assert system.max_overlap() < 0.01


def test_list_overflow_grows_without_repeating_a_step() -> None:
    reference = packing.loose_bed(50, 4.0, 4.0, LAW, 2.5, np.random.default_rng(9))
    small = packing.loose_bed(50, 4.0, 4.0, LAW, 2.5, np.random.default_rng(9))
    small.neighbours._allocate(max(4, int(small.neighbours.count[0])))
    small.neighbours.count[0] = 0
    small.neighbours.ref_pos[:] = np.inf
    reference.neighbours.ref_pos[:] = np.inf  # same first-step rebuild in both
    reference.run_steps(3000)
    small.run_steps(3000)
    assert small.neighbours.capacity > 4
    assert np.array_equal(small.particles.position, reference.particles.position)


def test_sliding_wall_drags_a_grain_to_rolling_at_two_sevenths() -> None:
    from bedload.dem.walls import FlatWall

    gravity, speed = 1.0, 1.0
    static = gravity / LAW.kn_per_mass
    particles = Particles(np.array([1.0]), np.array([[0.0, 0.5 - static, 0.0]]), 2.5)
    system = DemSystem(particles, LAW, gravity=(0.0, -gravity, 0.0),
                       walls=(FlatWall(0.0, "bottom", (speed, 0.0, 0.0)),))
    t_stick = 2.0 * speed / (7.0 * LAW.friction * gravity)
    system.advance(1.5 * t_stick)
    velocities = []
    for _ in range(50):
        system.advance(0.01 * t_stick)
        velocities.append(particles.velocity[0, 0])
    assert np.mean(velocities) == pytest.approx(2.0 / 7.0 * speed, rel=5e-3)


def test_settle_reaches_static_equilibrium_and_switches_the_damping_off() -> None:
    system = packing.loose_bed(30, 4.0, 4.0, LAW, 2.5, np.random.default_rng(11))
    packing.settle(system, gravity=1.0, threshold=1e-6, force_tolerance=1e-3, damping=10.0)
    assert system.damping == 0.0  # never left on for what follows (the coupled run)
    assert packing.at_rest(system, 1.0, 1e-6)
    # static: every free grain's contacts balance its weight, computed independently here
    moment, contacts = system.contact_moment()
    p = system.particles
    net = p.mass[:, None] * system.gravity
    for (i, j), f in zip(contacts["pairs"], contacts["force"], strict=False):
        net[i] += f
        if j >= 0:
            net[j] -= f
    free = p.kind == FREE
    assert np.max(np.linalg.norm(net[free], axis=1) / p.mass[free]) < 1e-3


def test_rest_check_damps_only_between_the_two_criteria() -> None:
    system = packing.loose_bed(30, 4.0, 4.0, LAW, 2.5, np.random.default_rng(11))
    assert not packing.rest_check(system, 1.0, 1e-6, 1e-3, 10.0)  # released at rest, unbalanced
    assert system.damping == 10.0  # KE criterion held (at rest at t = 0), forces did not
    system.damping = 0.0
    system.advance(0.2)  # falling: the energy criterion fails, the damping stays off
    assert not packing.rest_check(system, 1.0, 1e-6, 1e-3, 10.0) and system.damping == 0.0
