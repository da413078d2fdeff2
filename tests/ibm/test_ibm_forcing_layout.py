"""The branch-free forcing layout (deep runs, shell slots, neighbour codes, particle chunks)
against an independent numpy evaluation of eq. (3) with U_I from its definition."""

import dataclasses

import numpy as np
import pytest

from bedload.ibm import ForcingSums, ImmersedBoundary, NodeSet
from bedload.ibm.nodes import balanced_chunks


def channel(n=(24, 20, 24), h=0.1):
    """MAC node sets periodic in x and z, walled in y (the bedload layout), ghosts of 1."""
    periodic = (True, False, True)
    ghost = (1, 1, 1)
    sets = tuple(NodeSet(h, tuple(0.0 if a == c else 0.5 for a in range(3)),
                         tuple(n[a] + (1 if (a == c and not periodic[a]) else 0) for a in range(3)),
                         periodic, ghost) for c in range(3))
    centres = NodeSet(h, (0.5, 0.5, 0.5), n, periodic, ghost)
    shapes = tuple(tuple(s.count[a] + 2 for a in range(3)) for s in (*sets, centres))
    return ImmersedBoundary(sets, centres, shapes, 1.3 * h)


# a grain across the x and z seams, one touching the bottom wall, two overlapping shells
POSITIONS = np.array([[0.04, 1.0, 2.37], [1.2, 0.45, 1.2], [1.5, 1.4, 0.6], [2.08, 1.45, 0.62]])
RADII = np.array([0.5, 0.5, 0.45, 0.5])


def interpolated(field, nodes, idx, r, radius, rigid_at):
    """U_I of docs/ibm.md (Ikeno & Kajishima) at one node, straight from its definition."""
    h = nodes.h
    dist = np.linalg.norm(r)
    s = dist - radius
    weights, denominators, values = [], [], []
    us = rigid_at(radius / dist * r)
    for a in range(3):
        reach = abs(r[a]) * h / dist
        step = 1 if r[a] > 0 else -1
        q = idx[a] + step
        exists = nodes.periodic[a] or 0 <= q < nodes.count[a]
        if reach == 0.0 or s + reach < 0.5 * reach or not exists:
            weights.append(0.0), denominators.append(1.0), values.append(us)
            continue
        nb = list(idx)
        nb[a] = q % nodes.count[a]
        weights.append(reach ** 2), denominators.append(s + reach)
        values.append(field[tuple(nb[b] + nodes.ghost[b] for b in range(3))])
    total = sum(weights)
    if total == 0.0:
        return us
    value = us
    for a in range(3):
        beta = weights[a] * s / denominators[a] / total
        value += beta * (values[a] - us)
    return value


def reference_force(ib, c, field, velocity, omega, dt):
    """f of eq. (3) on component c, α = min(1, Σα_p), U_d the α_p-weighted mean of the grains'
    targets where shells overlap."""
    m, nodes = ib.markers[c], ib.velocity_nodes[c]
    total_alpha = np.zeros(field.size)
    np.add.at(total_alpha, m.node, m.alpha)
    target = np.zeros(field.size)
    for e in range(m.size):
        p, r, a = m.part[e], m.r[e], m.alpha[e]

        def rigid_at(x, p=p):
            return velocity[p, c] + np.cross(omega[p], x)[c]

        share = a / total_alpha[m.node[e]]
        tot = min(1.0, total_alpha[m.node[e]])
        value = rigid_at(r)
        if tot < 1.0:
            value = tot * value + (1.0 - tot) * interpolated(field, nodes, m.idx[e], r, ib.radii[p], rigid_at)
        target[m.node[e]] += share * value
    out = np.zeros(field.size)
    touched = total_alpha > 0
    out[touched] = np.minimum(1.0, total_alpha[touched]) * (target[touched] - field.reshape(-1)[touched]) / dt
    return out.reshape(field.shape)


@pytest.fixture(scope="module")
def forced():
    ib = channel()
    ib.place(POSITIONS, RADII)
    rng = np.random.default_rng(4)
    fields = [rng.normal(size=s) for s in ib.shapes[:3]]
    velocity, omega = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    force = [np.zeros(s) for s in ib.shapes[:3]]
    sums = ForcingSums.zeros(4)
    ib.add_forcing(fields, velocity, omega, 0.01, force, sums)
    return ib, fields, velocity, omega, force, sums


def test_layout_covers_seams_walls_and_shared_nodes(forced):
    ib = forced[0]
    m = ib.markers[1]  # v: its wall nodes are left out, the others exist
    rows = m.rows[m.row_range[0, 0]:m.row_range[-1, 1]]
    assert (rows[:, 7] < rows[:, 8]).any() and (rows[:, 7] == rows[:, 3]).any()  # deep runs, none
    assert m.shared.part.size > 0  # the overlapping pair shares nodes
    assert (m.idx[:, 0] == 0).any() and (m.idx[:, 0] == 23).any()  # across the x seam
    assert m.idx[:, 1].min() == 1  # v on the bottom wall is left out


@pytest.mark.parametrize("c", [0, 1, 2])
def test_forcing_matches_eq3_with_the_interpolation_from_its_definition(forced, c):
    ib, fields, velocity, omega, force, _ = forced
    expected = reference_force(ib, c, fields[c], velocity, omega, 0.01)
    scale = np.abs(expected).max()
    assert np.abs(force[c] - expected).max() <= 1e-12 * scale
    assert np.count_nonzero(expected) > 1000


def test_results_do_not_depend_on_the_particle_chunks(forced):
    ib, fields, velocity, omega, force, sums = forced
    moments = ib.field_moments(fields)
    built = ib.markers
    for bounds in ([0, 4], [0, 1, 2, 3, 4], [0, 0, 3, 4]):
        ib.markers = [dataclasses.replace(m, chunks=np.array(bounds, np.int64)) for m in ib.markers]
        again = [np.zeros(s) for s in ib.shapes[:3]]
        other = ForcingSums.zeros(4)
        ib.add_forcing(fields, velocity, omega, 0.01, again, other)
        assert all(np.array_equal(a, b) for a, b in zip(force, again, strict=False))
        assert np.array_equal(sums.force, other.force) and np.array_equal(sums.moment, other.moment)
        again_moments = ib.field_moments(fields)
        assert np.array_equal(moments.integral, again_moments.integral)
        assert np.array_equal(moments.moment, again_moments.moment)
    ib.markers = built


def test_balanced_chunks_split_the_work_evenly_in_order():
    work = np.array([376, 422, 339, 427, 356, 756, 755, 760, 751, 10, 0, 0])
    bounds = balanced_chunks(work, 2)
    assert bounds[0] == 0 and bounds[-1] == work.size and np.all(np.diff(bounds) >= 0)
    halves = [work[a:b].sum() for a, b in zip(bounds[:-1], bounds[1:], strict=False)]
    assert abs(halves[0] - halves[1]) <= work.max()
    assert list(balanced_chunks(np.zeros(0, np.int64), 3)) == [0, 0, 0, 0]
