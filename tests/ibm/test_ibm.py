"""Unit tests of the IBM kernels: solid fraction, forcing (eq. 3), load sums."""

import numpy as np
import pytest

from bedload.ibm import (
    ForcingSums,
    ImmersedBoundary,
    NodeSet,
    _kernels,
    build_markers,
    solid_fraction,
)
from bedload.ibm.boundary import FieldMoments
from bedload.ibm.loads import hydrodynamic_loads


def cube_nodes(n, h, offset=(0.5, 0.5, 0.5), periodic=(True, True, True)):
    return NodeSet(h, offset, (n, n, n), periodic)


def volume_error(cells_per_diameter):
    h = 1.0 / cells_per_diameter
    n = int(np.ceil(2.0 / h))
    nodes = cube_nodes(n, h)
    centre = np.array([[0.5 * n * h + 0.137 * h, 0.5 * n * h - 0.21 * h, 0.5 * n * h + 0.05 * h]])
    m = build_markers(nodes, centre, np.array([0.5]), 1.3 * h)
    alpha = solid_fraction(m)
    return abs(alpha.sum() * h**3 / (np.pi / 6) - 1.0)


def test_volume_converges_to_sphere_volume():
    errors = [volume_error(c) for c in (5, 10, 20)]
    assert errors[2] < 5e-3
    assert errors[0] > errors[1] > errors[2]
    # second order in Δ_α/R: halving h divides the error by about 4 (noisy at low resolution)
    assert errors[1] / errors[2] > 2.5


def test_profile_endpoints_and_symmetry():
    t = 0.13
    assert _kernels.sinusoidal_fraction(-t, t) == 1.0
    assert _kernels.sinusoidal_fraction(t, t) == 0.0
    assert _kernels.sinusoidal_fraction(0.0, t) == pytest.approx(0.5)
    for s in (0.01, 0.03, 0.06):
        assert _kernels.sinusoidal_fraction(s, t) + _kernels.sinusoidal_fraction(-s, t) == pytest.approx(1.0)


def test_profile_sine_is_within_two_ulp_of_math_sin():
    # the profile's inlined Taylor sine (its only range is |x| <= π/2)
    x = np.concatenate([np.linspace(-np.pi / 2, np.pi / 2, 20001),
                        np.random.default_rng(3).uniform(-np.pi / 2, np.pi / 2, 20000)])
    mine = np.array([_kernels._sine(v) for v in x])
    assert np.all(np.abs(mine - np.sin(x)) <= 2 * np.spacing(np.abs(np.sin(x))))
    assert _kernels._sine(0.0) == 0.0 and _kernels._sine(np.pi / 2) == 1.0


def test_periodic_image_gives_same_fraction_sum():
    h, n = 0.1, 24
    nodes = cube_nodes(n, h, offset=(0.0, 0.5, 0.5))
    inside = build_markers(nodes, np.array([[1.2, 1.2, 1.2]]), np.array([0.5]), 1.3 * h)
    across = build_markers(nodes, np.array([[0.03, 2.38, 1.2]]), np.array([0.5]), 1.3 * h)
    a_in = solid_fraction(inside)
    a_x = solid_fraction(across)
    assert a_x.sum() == pytest.approx(a_in.sum(), rel=2e-3)
    assert a_x[0, :, :].sum() > 0 and a_x[-1, :, :].sum() > 0
    assert a_x[:, 0, :].sum() > 0 and a_x[:, -1, :].sum() > 0
    # same node set shifted by whole cells: identical entries
    shifted = build_markers(nodes, np.array([[0.03 + 1.0, 2.38 - 1.0, 1.2]]), np.array([0.5]), 1.3 * h)
    assert solid_fraction(shifted).sum() == pytest.approx(a_x.sum(), rel=1e-12)


def test_bounded_axis_skips_missing_nodes():
    h, n = 0.1, 20
    nodes = NodeSet(h, (0.5, 0.0, 0.5), (n, n + 1, n), (True, False, True))
    m = build_markers(nodes, np.array([[1.0, 0.1, 1.0]]), np.array([0.5]), 1.3 * h)
    assert m.idx[:, 1].min() >= 0 and m.idx[:, 1].max() <= n
    # the wall face y = 0 (index 0) is a boundary node the forcing cannot change: left out
    assert m.idx[:, 1].min() == 1
    assert m.r[:, 1].min() == pytest.approx(0.0)


def test_overlapping_shells_are_capped_and_share_forcing():
    h, n = 0.1, 30
    nodes = cube_nodes(n, h)
    centres = np.array([[1.0, 1.5, 1.5], [1.98, 1.5, 1.5]])
    m = build_markers(nodes, centres, np.array([0.5, 0.5]), 1.3 * h)
    alpha = solid_fraction(m)
    assert alpha.max() == 1.0
    raw = np.zeros(nodes.count)
    np.add.at(raw, tuple(m.idx.T), m.alpha)
    assert raw.max() > 1.0
    assert np.allclose(alpha, np.minimum(raw, 1.0))


def mac_boundary(n, h, positions, radii):
    sets = tuple(NodeSet(h, tuple(0.0 if a == c else 0.5 for a in range(3)), (n, n, n), (True,) * 3)
                 for c in range(3))
    centres = NodeSet(h, (0.5, 0.5, 0.5), (n, n, n), (True,) * 3)
    ib = ImmersedBoundary(sets, centres, ((n, n, n),) * 4, 1.3 * h)
    ib.place(positions, radii)
    return ib


def node_coordinates(nodes):
    return np.meshgrid(*(nodes.positions(a) for a in range(3)), indexing="ij")


def test_translating_field_needs_no_forcing():
    """A predictor already equal to the particle's translation is left alone (U_I = u_p)."""
    h, n = 0.1, 24
    pos = np.array([[1.21, 1.17, 1.23]])
    ib = mac_boundary(n, h, pos, np.array([0.5]))
    up = np.array([[0.3, -0.2, 0.1]])
    fields = [np.full((n, n, n), up[0, c]) for c in range(3)]
    force = [np.zeros((n, n, n)) for _ in range(3)]
    ib.add_forcing(fields, up, np.zeros((1, 3)), 0.01, force, ForcingSums.zeros(1))
    assert max(abs(f).max() for f in force) < 1e-12


def test_interpolation_exact_for_linear_profile_at_a_plane_surface():
    """U_I reproduces a field linear in the normal distance that equals u_s on the surface.

    A huge sphere is locally a plane (oblique normal); on it ũ = u_s + G s, s the normal distance.
    U_I is read back from the forcing of eq. (3): U_d = ũ + f Δt/α = α u_s + (1 − α) U_I.
    """
    h, n, R, us, dt = 0.1, 16, 1e4, 0.3, 0.01
    normal = np.array([0.6, 0.0, 0.8])
    centre = np.array([0.8, 0.8, 0.8]) - R * normal
    nodes = NodeSet(h, (0.0, 0.5, 0.5), (n, n, n), (False, False, False))
    ib = ImmersedBoundary((nodes,) * 3, nodes, ((n, n, n),) * 4, 1.3 * h)
    ib.place(centre[None, :], np.array([R]))
    X = node_coordinates(nodes)
    field = us + 2.0 * (np.sqrt(sum((X[a] - centre[a]) ** 2 for a in range(3))) - R)
    force = [np.zeros((n, n, n)) for _ in range(3)]
    ib.add_forcing([field] * 3, np.full((1, 3), us), np.zeros((1, 3)), dt, force, ForcingSums.zeros(1))
    m = ib.markers[0]
    checked = 0
    for e in range(m.size):
        i, j, k = m.idx[e]
        a = m.alpha[e]
        outside = np.linalg.norm(m.r[e]) - R > -0.25 * h  # nearer the surface than any fallback
        if outside and a < 1 and all(0 < q < n - 1 for q in (i, j, k)):
            desired = field[i, j, k] + force[0][i, j, k] * dt / a
            value = (desired - a * us) / (1.0 - a)
            assert value == pytest.approx(field[i, j, k], abs=1e-6)
            checked += 1
    assert checked > 10


def test_forcing_inside_imposes_particle_velocity_and_sums_match():
    h, n, dt = 0.1, 24, 0.02
    pos = np.array([[1.2, 1.2, 1.2], [0.3, 0.4, 0.35]])
    radii = np.array([0.5, 0.25])
    ib = mac_boundary(n, h, pos, radii)
    up = np.array([[1.0, 0.0, 0.0], [0.0, -0.5, 0.2]])
    om = np.array([[0.0, 0.0, 3.0], [1.0, 0.0, 0.0]])
    rng = np.random.default_rng(1)
    fields = [rng.normal(size=(n, n, n)) * 0.1 for _ in range(3)]
    force = [np.zeros((n, n, n)) for _ in range(3)]
    sums = ForcingSums.zeros(2)
    ib.add_forcing(fields, up, om, dt, force, sums)
    # deep inside the first sphere (α = 1): f = (u_p + ω×r − ũ)/Δt
    nodes = ib.velocity_nodes[0]
    X = node_coordinates(nodes)
    rel = [X[a] - pos[0, a] for a in range(3)]
    inner = np.sqrt(sum(r**2 for r in rel)) < 0.3
    target = up[0, 0] + om[0, 1] * rel[2] - om[0, 2] * rel[1]
    assert np.allclose(force[0][inner], (target[inner] - fields[0][inner]) / dt)
    # no force where α = 0
    assert np.all(force[0][ib.alpha[0] == 0] == 0)
    # per-particle sums add up to the field totals, torque from the field
    total = np.array([f.sum() * h**3 for f in force])
    assert np.allclose(sums.force.sum(axis=0), total)
    torque = np.zeros(3)
    moment = np.zeros((3, 3))
    for c in range(3):
        X = node_coordinates(ib.velocity_nodes[c])
        rel = np.stack([X[a] - pos[0, a] for a in range(3)], axis=-1)
        rel -= np.round(rel / (n * h)) * n * h
        fvec = np.zeros(rel.shape)
        fvec[..., c] = force[c] * (np.linalg.norm(rel, axis=-1) < 0.7)
        torque += np.cross(rel, fvec).sum(axis=(0, 1, 2)) * h**3
        moment[c] = np.einsum("xyz,xyzb->b", fvec[..., c], rel) * h**3
    assert np.allclose(sums.torque[0], torque)
    assert np.allclose(sums.moment[0], moment)


def test_field_moments_of_rigid_rotation():
    """∫α_p r×u dv of u = ω×r is the fluid-filled sphere's angular momentum (2/5) V R² ω."""
    h, n = 0.05, 48
    pos = np.array([[1.2, 1.2, 1.2]])
    R = 0.5
    ib = mac_boundary(n, h, pos, np.array([R]))
    om = np.array([0.0, 0.0, 1.0])
    fields = []
    for c in range(3):
        X = node_coordinates(ib.velocity_nodes[c])
        rel = [X[a] - pos[0, a] for a in range(3)]
        fields.append(om[(c + 1) % 3] * rel[(c + 2) % 3] - om[(c + 2) % 3] * rel[(c + 1) % 3])
    mom = ib.field_moments(fields)
    volume = 4 / 3 * np.pi * R**3
    assert mom.angular[0, 2] == pytest.approx(0.4 * volume * R**2, rel=2e-2)
    assert abs(mom.integral[0]).max() < 1e-3 * volume
    # ∫ u⊗r of a rotation is antisymmetric: ω×r ⊗ r → −ε·ω I_V
    assert mom.moment[0, 0, 1] == pytest.approx(-mom.moment[0, 1, 0], rel=1e-6)


def test_loads_assembly_signs():
    forcing = ForcingSums(np.array([[1.0, 0, 0]]), np.array([[0, 0, 2.0]]), np.zeros((1, 3, 3)))
    rate = FieldMoments(np.array([[0.5, 0, 0]]), np.zeros((1, 3)), np.zeros((1, 3, 3)))
    loads = hydrodynamic_loads(2.0, np.array([0.5]), np.zeros((1, 3)), np.zeros((1, 3)), forcing, rate,
                               hydrostatic_pressure=np.array([3.0]))
    assert np.allclose(loads.force, [[2.0 * (0.5 - 1.0), 0, 0]])
    assert np.allclose(loads.torque, [[0, 0, -4.0]])
    assert np.allclose(loads.stresslet[0], -3.0 * np.pi / 6 * np.eye(3))


def test_stress_integral_of_linear_shear_and_uniform_pressure():
    """u = Γ̇ y, p = p0: ∫α_p σ = V_α [−p0 I + η Γ̇ (e_x⊗e_y + e_y⊗e_x)] with V_α = Σ α_p h³."""
    h, n = 0.1, 24
    pos = np.array([[1.2, 1.2, 1.2]])
    ib = mac_boundary(n, h, pos, np.array([0.5]))
    X = node_coordinates(ib.velocity_nodes[0])
    fields = [0.7 * X[1], np.zeros((n, n, n)), np.zeros((n, n, n))]
    pressure = np.full((n, n, n), 2.0)
    sigma = ib.stress_integral(fields, pressure, 0.3)
    volume = ib.alpha[3].sum() * h**3
    expected = volume * (-2.0 * np.eye(3) + 0.3 * 0.7 * (np.eye(3)[0][:, None] * np.eye(3)[1] + np.eye(3)[1][:, None] * np.eye(3)[0]))
    assert np.allclose(sigma[0], expected)
