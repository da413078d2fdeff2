"""The lubrication force of Appendix D (eq. D1): the law, its resolved-gap form, the candidate
pairs, and the DEM subcycles with the force re-evaluated every step in the compiled loop."""

import numpy as np
import pytest

from bedload.dem.lubrication import CandidatePairs, Lubrication


def test_lubrication_formula_and_cutoff():
    eta, R = 0.7, 0.5
    lub = Lubrication(eta, box=(10.0, 10.0, 10.0))
    gap = 0.1
    pos = np.array([[1.0, 1.0, 1.0], [1.0 + 2 * R + gap, 1.0, 1.0]])
    vel = np.array([[0.2, 0.0, 0.0], [-0.1, 0.0, 0.0]])
    f = lub.forces(pos, vel, np.array([R, R]))
    expected = -6 * np.pi * eta * 0.3 / (gap + 4e-4 * R) * (R / 2) ** 2
    assert f[0, 0] == pytest.approx(expected)
    assert np.allclose(f[0], -f[1])
    far = pos.copy()
    far[1, 0] += 0.2  # gap 0.3 > R/2
    assert np.all(lub.forces(far, vel, np.array([R, R])) == 0)
    wall = Lubrication(eta, box=(10.0, 10.0, 10.0), walls=(0.0, 10.0))
    fw = wall.forces(np.array([[5.0, R + gap, 5.0]]), np.array([[0.0, -1.0, 0.0]]), np.array([R]))
    assert fw[0, 1] == pytest.approx(6 * np.pi * eta * R**2 / (gap + 4e-4 * R))


def test_resolved_gap_lubrication_adds_only_the_unresolved_part():
    """cutoff δ_c: eq. (D1) less its value at δ_c, zero at and above δ_c, for pairs and walls."""
    eta, R, cut = 0.7, 0.5, 0.1
    lub = Lubrication(eta, box=(10.0, 10.0, 10.0), walls=(0.0, 10.0), cutoff=cut)
    vel = np.array([[0.2, 0.0, 0.0], [-0.1, 0.0, 0.0]])
    for gap, factor in ((0.04, 1 / (0.04 + 2e-4) - 1 / (cut + 2e-4)), (cut, 0.0), (0.2, 0.0)):
        pos = np.array([[1.0, 5.0, 1.0], [1.0 + 2 * R + gap, 5.0, 1.0]])
        f = lub.forces(pos, vel, np.array([R, R]))
        assert f[0, 0] == pytest.approx(-6 * np.pi * eta * 0.3 * factor * (R / 2) ** 2, abs=1e-12)
        fw = lub.forces(np.array([[5.0, R + gap, 5.0]]), np.array([[0.0, -1.0, 0.0]]), np.array([R]))
        assert fw[0, 1] == pytest.approx(6 * np.pi * eta * R**2 * factor, abs=1e-12)


@pytest.mark.parametrize("cutoff", [None, 0.1])
def test_candidate_pairs_give_the_all_pairs_force_bit_for_bit(cutoff):
    """A random walk of a dense periodic packing: at every step the force over the Verlet list
    of ``CandidatePairs`` equals the force over all pairs to the bit, the list is rebuilt as the
    grains move and not at every step, and it holds far fewer pairs than all of them."""
    rng = np.random.default_rng(5)
    box, count = (4.0, 4.0, 4.0), 60
    radii = rng.uniform(0.45, 0.55, count)
    positions = rng.uniform(0.0, 4.0, (count, 3))
    velocities = rng.standard_normal((count, 3))
    lub = Lubrication(0.7, box=box, periodic=(True, False, True), walls=(0.0, 4.0), cutoff=cutoff)
    candidates = CandidatePairs(lub.reach(radii), 0.1, box, (True, False, True))
    for _ in range(200):
        positions += 0.004 * rng.standard_normal((count, 3))
        pairs = candidates.pairs(positions, radii)
        assert np.array_equal(lub.forces(positions, velocities, radii, pairs),
                              lub.forces(positions, velocities, radii))
    assert 1 < candidates.builds < 100
    assert pairs.shape[0] < count * (count - 1) // 4


def _stepped_in_python(system, duration, force, torque, lubrication, candidates):
    """The reference: one ``DemSystem.step`` per DEM step, the load of each step the held force
    plus eq. (D1) at the step's start, evaluated from Python."""
    p = system.particles
    remaining = duration
    while remaining > 1e-9 * system.dt_dem:
        step = min(system.dt_dem, remaining)
        pairs = candidates.pairs(p.position, p.radius)
        system.step(step, force + lubrication.forces(p.position, p.velocity, p.radius, pairs),
                    torque)
        remaining -= step


@pytest.mark.parametrize(("cutoff", "virtual"), [(None, False), (0.1, True)])
def test_compiled_lubricated_subcycles_match_python_steps_bit_for_bit(cutoff, virtual):
    """``DemSystem.advance_lubricated`` (the force re-evaluated inside the compiled loop) gives
    the state of stepping one DEM step at a time from Python, to the bit, over substeps of a
    falling loose bed with a changing held load, a virtual mass, candidate-list rebuilds and a
    neighbour list that overflows and grows."""
    from bedload.dem import packing
    from bedload.dem.contacts import ContactLaw

    law = ContactLaw(restitution=0.7, t_col=1e-2, kt_ratio=0.2857, friction=0.25)
    systems = [packing.loose_bed(40, 4.0, 4.0, law, 2.5, np.random.default_rng(11))
               for _ in range(2)]
    for system in systems:
        system.neighbours._allocate(4)  # the first rebuild overflows and grows the list
        system.neighbours.count[0] = 0
        system.neighbours.ref_pos[:] = np.inf
        if virtual:
            system.set_virtual_mass(0.3 * system.particles.mass)
    n = systems[0].particles.n
    box, periodic = (4.0, 40.0, 4.0), (True, False, True)
    lubrication = Lubrication(0.05, box=box, periodic=periodic, walls=(0.0, 40.0), cutoff=cutoff)
    candidates = [CandidatePairs(lubrication.reach(systems[0].particles.radius), 0.1, box, periodic)
                  for _ in range(2)]
    rng = np.random.default_rng(2)
    for _ in range(60):
        force, torque = 0.05 * rng.standard_normal((2, n, 3))
        duration = 47.3 * systems[0].dt_dem
        systems[0].advance_lubricated(duration, force, torque, lubrication, candidates[0])
        _stepped_in_python(systems[1], duration, force, torque, lubrication, candidates[1])
    compiled, stepped = (s.particles for s in systems)
    for name in ("position", "velocity", "acceleration", "jerk", "omega", "omega_dot"):
        assert np.array_equal(getattr(compiled, name), getattr(stepped, name)), name
    assert systems[0].time == systems[1].time
    assert systems[0].neighbours.capacity > 4
    assert candidates[0].builds == candidates[1].builds > 1
    lub = lubrication.forces(compiled.position, compiled.velocity, compiled.radius)
    assert np.any(lub != 0.0)  # grains came within the lubrication range


def test_lubrication_pairs_enter_the_contact_list_at_the_middle_of_the_gap():
    """``pair_contacts``: each pair in range is one contact, its force the law's on the first
    grain (summing to ``Lubrication.forces``), its moment f ⊗ (R_p + δ/2) n on either grain;
    pairs out of range are not listed."""
    from bedload.dem.lubrication import pair_contacts

    eta, box = 0.7, (10.0, 10.0, 10.0)
    lub = Lubrication(eta, box=box, periodic=(True, False, True), cutoff=0.1)
    radii = np.array([0.5, 0.45, 0.5])
    gap = 0.04
    positions = np.array([[1.0, 5.0, 1.0], [1.0, 5.0 + 0.95 + gap, 1.0], [9.5, 5.0, 1.0]])
    velocities = np.array([[0.0, 0.3, 0.1], [0.0, -0.2, 0.0], [0.0, 0.0, 0.0]])
    pairs = np.array([[0, 1], [0, 2], [1, 2]])  # 0-2: a periodic gap of 0.5, out of range
    moment, contacts = pair_contacts(lub, positions, velocities, radii, pairs)
    assert contacts["pairs"].tolist() == [[0, 1]]
    f = contacts["force"][0]
    assert np.allclose(f, lub.forces(positions, velocities, radii)[0])
    assert f[1] < 0.0  # the approaching grain above pushes grain 0 down
    n = np.array([0.0, 1.0, 0.0])
    assert np.allclose(contacts["branch"][0], (0.95 + gap) * n)
    assert np.allclose(moment[0], np.outer(f, (0.5 + gap / 2) * n))
    assert np.allclose(moment[1], np.outer(f, (0.45 + gap / 2) * n))
    assert not moment[2].any()
