"""The converged IBM forcing (``[ibm] forcing = "converged"``, docs/ibm.md): a carried force
whose steady state does not depend on Δt, its load sums, and its exact restart."""

import numpy as np
import pytest
from conftest import advance, restarted_state_matches

from bedload.coupling import CONVERGED_SCHEME, CouplingParameters
from bedload.errors import ConfigError
from bedload.grid import Grid
from bedload.scenes._ibm_common import coupled_model
from bedload.scenes.periodic_array import drag_coefficient

CONVERGED = CONVERGED_SCHEME


def two_settling_spheres(params=CONVERGED):
    grid = Grid((12, 16, 12), 1.0 / 4, (True, False, True))
    positions = np.array([[1.5, 2.6, 1.5], [1.45, 1.3, 1.6]])
    return coupled_model(grid, 0.5, params, [1.0, 0.9], positions, ["free", "free"],
                         density_ratio=2.0, gravity=(0.0, -1.0, 0.0), walls_y=True)


def test_unknown_forcing_scheme_is_refused():
    with pytest.raises(ConfigError, match="ibm.forcing"):
        CouplingParameters(forcing="magic")


def test_restart_with_the_carried_force_is_bit_for_bit(tmp_path):
    _, saved = restarted_state_matches(two_settling_spheres, tmp_path / "c.h5")
    assert any(np.abs(f).max() > 0 for f in saved["carried_force"])


def test_carried_force_lives_only_on_the_grains_nodes_and_its_sums_are_the_grains_shares():
    """After grains moved, the carried force is zero off their marker nodes, and the grains'
    shares of it (``force_sums``, overlapping shells split α_p/Σα) add up to the whole field."""
    model = two_settling_spheres()
    advance(model, 4)
    ibm, force = model.ibm, model._force
    for c, m in enumerate(ibm.markers):
        mask = np.zeros(force[c].size, bool)
        mask[m.node] = True
        assert not np.any(force[c].reshape(-1)[~mask])
    from bedload.ibm import ForcingSums

    sums = ForcingSums.zeros(2)
    ibm.force_sums(force, sums)
    h3 = model.fluid.grid.dx ** 3
    for c in range(3):
        assert sums.force[:, c].sum() == pytest.approx(force[c].sum() * h3, rel=1e-12, abs=1e-12)


def prescribed_spheres(params=CONVERGED, walls_y=True):
    """Three spheres moving at set velocities: two whose shells share nodes, one across the
    periodic x seam and into the bottom wall (across the y seam without walls)."""
    grid = Grid((12, 16, 12), 1.0 / 4, (True, not walls_y, True))
    positions = np.array([[1.5, 2.6, 1.5], [1.5, 1.52, 1.45], [0.1, 0.4, 2.9]])
    velocity = np.array([[0.3, -0.2, 0.1], [-0.1, 0.0, 0.4], [0.2, 0.1, -0.3]])
    return coupled_model(grid, 1.0, params, [1.0, 1.0, 1.0], positions, ["prescribed"] * 3,
                         velocity=velocity, walls_y=walls_y)


def _enclosed_by_alpha(ibm, grid):
    """The cells all six of whose faces have α_IBM > 0, from the solid fractions (the definition
    ``carry_force`` finds from the entries)."""
    inner = tuple(slice(1, n + 1) for n in grid.cells)
    enclosed = np.ones(grid.cells, bool)
    for c in range(3):
        forced = ibm.alpha[c] > 0.0
        upper = list(inner)
        upper[c] = slice(2, grid.cells[c] + 2)
        high = forced[tuple(upper)]
        if grid.periodic[c]:  # the last cell's upper face is the first one's lower face
            high = np.roll(forced[inner], -1, axis=c)
        enclosed &= forced[inner] & high
    return np.flatnonzero(enclosed)


def test_carry_force_keeps_the_force_on_the_new_nodes_and_finds_the_enclosed_cells():
    model = prescribed_spheres()
    advance(model, 2, 0.05)
    ibm, grid = model.ibm, model.fluid.grid
    assert any(m.shared.part.size for m in ibm.markers)  # the case has shared nodes
    before = [f.copy() for f in model._force]
    p = model.dem.particles
    p.position[:] += 0.3 * grid.dx * np.array([1.0, -1.0, 0.5])  # nodes left and entered
    assert ibm.place(p.position, p.radius + model.params.radius_shift * grid.dx)
    cells = ibm.carry_force(model._force, grid)
    for c, m in enumerate(ibm.markers):
        listed = np.zeros(before[c].size, bool)
        listed[m.node] = True
        expected = np.where(listed, before[c].reshape(-1), 0.0)
        assert np.array_equal(model._force[c].reshape(-1), expected)
        assert np.any(before[c].reshape(-1)[~listed])  # some force was dropped
    assert cells.size and np.array_equal(cells, _enclosed_by_alpha(ibm, grid))


def _enclosed_fluid_by_labels(ibm, grid):
    """The cells outside the largest set of cells joined through faces of α_IBM = 0, labelled
    by scipy from the solid fractions (the definition ``carry_force(..., enclosed_fluid=True)``
    finds from the entries with its own fill)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    inner = tuple(slice(1, n + 1) for n in grid.cells)
    index = np.arange(grid.n_cells).reshape(grid.cells)
    rows, cols = [], []
    for c in range(3):
        forced = ibm.alpha[c][inner] > 0.0  # the lower face of every cell
        if grid.periodic[c]:
            upper_face = np.roll(forced, -1, axis=c)
            neighbour = np.roll(index, -1, axis=c)
            keep = ~upper_face
        else:  # the last cell's upper face is the wall
            take = [slice(None)] * 3
            take[c] = slice(1, None)
            upper_face = forced[tuple(take)]
            drop = [slice(None)] * 3
            drop[c] = slice(0, -1)
            neighbour = np.zeros_like(index)
            neighbour[tuple(drop)] = index[tuple(take)]
            keep = np.zeros(grid.cells, bool)
            keep[tuple(drop)] = ~upper_face
        rows.append(index[keep])
        cols.append(neighbour[keep])
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(r.size), (r, c)), shape=(grid.n_cells, grid.n_cells))
    labels = connected_components(graph, directed=False)[1]
    return np.flatnonzero(labels != np.bincount(labels).argmax())


@pytest.mark.parametrize("walls_y", [True, False])
def test_enclosed_fluid_is_every_cell_the_forced_faces_cut_off(walls_y):
    """The grains' insides, the cells between the touching shells and the cells between a
    shell and the wall, against an independent labelling; the six-faces rule's cells are
    among them."""
    model = prescribed_spheres(walls_y=walls_y)
    advance(model, 2, 0.05)
    ibm, grid = model.ibm, model.fluid.grid
    six_faces = ibm.carry_force(model._force, grid)
    enclosed = ibm.carry_force(model._force, grid, enclosed_fluid=True)
    expected = _enclosed_fluid_by_labels(ibm, grid)
    assert np.array_equal(enclosed, expected)
    assert np.all(np.isin(six_faces, enclosed))
    if walls_y:  # the cells between the third shell and the wall
        assert enclosed.size > six_faces.size
    assert np.array_equal(ibm.carry_force(model._force, grid), six_faces)  # buffers left clean


def test_the_increment_is_applied_at_the_marker_nodes_as_over_the_whole_field():
    model = prescribed_spheres()
    advance(model, 1, 0.05)
    ibm, grid, p = model.ibm, model.fluid.grid, model.dem.particles
    rng = np.random.default_rng(3)
    predictor = [rng.standard_normal(grid.shape) for _ in range(3)]
    increment = [np.zeros(grid.shape) for _ in range(3)]
    from bedload.ibm import ForcingSums

    ibm.add_forcing(predictor, p.velocity, p.omega, 0.01, increment, ForcingSums.zeros(p.n))
    force = [f.copy() for f in model._force]
    expected_u, expected_f = [a.copy() for a in predictor], [f.copy() for f in force]
    for c in range(3):
        inner = grid.interior_slices(c)
        expected_u[c][inner] += 0.01 * increment[c][inner]
        expected_f[c][inner] += increment[c][inner]
    ibm.add_increment(increment, predictor, force, 0.01)
    for c in range(3):
        assert np.array_equal(predictor[c], expected_u[c])
        assert np.array_equal(force[c], expected_f[c])
        assert not np.any(increment[c])


def test_steady_drag_does_not_depend_on_the_time_step():
    """The fixed point of the carried force holds ũ = U_d at every forced node, with the
    pressure increment zero: nothing in it depends on Δt (the paper's forcing leaves a slip
    ∝ Δt: K = 3.665 / 4.016 at Δt ν/Δx² = 0.5 / 0.25, docs/ibm.md)."""
    k_large = drag_coefficient(0.125, 5, CONVERGED, viscous_number=0.5, tolerance=1e-7).K
    k_small = drag_coefficient(0.125, 5, CONVERGED, viscous_number=0.25, tolerance=1e-7).K
    paper = drag_coefficient(0.125, 5, CouplingParameters(), viscous_number=0.5, tolerance=1e-7).K
    assert k_small == pytest.approx(k_large, rel=1e-4)
    assert abs(paper - k_large) > 0.05 * k_large


def test_carried_force_of_a_sphere_in_shear_does_not_wind_up():
    """Without the mass source in the cells enclosed by forced faces, the shell's blended
    targets ask those cells for a divergence the projection removes again each substep, and
    the carried force grows without bound (by ~17 per step here) while ω stays put."""
    from bedload.scenes.shear_sphere import shear_model, viscous_dt

    model = shear_model((4.0, 5.0, 4.0), 5, 1.0, CONVERGED)
    dt = viscous_dt(model, 0.5)
    peaks = []
    for _ in range(3):
        advance(model, 20, dt)
        peaks.append(max(np.abs(f).max() for f in model._force))
    assert peaks[2] == pytest.approx(peaks[1], rel=0.03)
    assert -2.0 * model.dem.particles.omega[0, 2] == pytest.approx(1.0, rel=0.08)


@pytest.mark.parametrize("relaxation", [0.0, 1.5])
def test_relaxation_outside_its_range_is_refused(relaxation):
    with pytest.raises(ConfigError, match="ibm.relaxation"):
        CouplingParameters(forcing="converged", relaxation=relaxation)


def held_dense_bed_loads(scheme: str, steps: int = 60) -> list[float]:
    """The largest load on a free grain of the demo bed at each of ``steps`` steps (Δt = 0.005),
    every grain held at rest (so every target can be met), with the stability maps' ``[ibm]``
    settings ``scheme``."""
    import tempfile
    from pathlib import Path

    from bedload import build_simulation, load_config
    from bedload.dem.particles import FREE
    from bedload.validation.cases.stability_bed import ROOT, SCHEMES, restore_demo_bed

    with tempfile.TemporaryDirectory() as scratch:
        config = load_config(ROOT / "configs" / "demo.toml").replace(
            run={"output": str(Path(scratch) / "unused.h5"), "checkpoint_interval": 0.0},
            ibm=SCHEMES[scheme])
        sim = build_simulation(config)
        restore_demo_bed(sim)
    model, p = sim.model, sim.model.dem.particles
    model.grains_held = True
    p.velocity[:] = 0.0
    p.omega[:] = 0.0
    free = p.kind == FREE
    largest = []
    for _ in range(steps):
        model.time_step(0.005)
        largest.append(float(np.abs(model.loads.force[free]).max()))
    return largest


@pytest.mark.parametrize("scheme", ["converged, α increment",
                                    "converged, full increment, enclosed fluid",
                                    "converged, capped increment, enclosed fluid"])
def test_the_loads_of_a_held_dense_bed_settle(scheme):
    """The demo bed held still: the loads follow the flow's slow adjustment and settle, with
    eq. (3)'s α in the increment or with the ``enclosed_fluid`` mass source."""
    largest = held_dense_bed_loads(scheme)
    assert max(largest[40:]) <= max(largest[10:20])


def test_the_six_faces_mass_source_winds_up_a_held_dense_bed():
    """The failure ``enclosed_fluid`` removes: with the full increment and only the cells of six
    forced faces keeping their divergence (less its mean), the pores the shells close and the
    targets' net volume flux are asked to vanish by every projection and put back by every
    increment, so the carried force, the pore pressure and the loads grow linearly
    (docs/ibm.md "The converged forcing")."""
    largest = held_dense_bed_loads("converged")  # past the first steps' transient:
    assert np.all(np.diff(largest[30:]) > 0.0) and largest[-1] > 1.3 * largest[29]


def test_the_enclosed_fluid_fill_finds_the_largest_body_on_random_grids():
    """``_kernels._enclosed_fluid`` on small grids of every mix of periodic and walled axes with
    random forced faces (wall faces never, none above a random row): the cells it keeps are one
    component of an independent labelling, and the largest."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from bedload.ibm._kernels import _enclosed_fluid

    rng = np.random.default_rng(1)
    checked = 0
    while checked < 150:
        cells = tuple(int(x) for x in rng.integers(1, 6, 3))
        periodic = tuple(bool(x) for x in rng.integers(0, 2, 3))
        if any(not periodic[a] and cells[a] < 2 for a in range(3)):
            continue
        top, share = rng.integers(0, cells[1] + 1), rng.uniform(0.05, 0.7)
        shape = np.array([[n + 2 for n in cells]] * 3, np.int64)
        forced, marks = [], []
        for c in range(3):
            counts = [n + 1 if a == c and not periodic[a] else n for a, n in enumerate(cells)]
            f = rng.random(counts) < share
            if not periodic[c]:
                wall = [slice(None)] * 3
                for side in (0, cells[c]):
                    wall[c] = side
                    f[tuple(wall)] = False
            f[:, top:, :] = False
            mark = np.zeros(shape[c], np.int8)
            at = np.argwhere(f) + 1
            mark[tuple(at.T)] = 1
            forced.append(f)
            marks.append(mark.reshape(-1))
        count = int(np.prod(cells))
        flags = np.zeros(count, np.int8)
        highest = max(int(np.flatnonzero(f.any(axis=(0, 2))).max(initial=-1)) for f in forced)
        _enclosed_fluid(np.array(cells, np.int64), np.array(periodic), np.ones((3, 3), np.int64),
                        shape, highest, marks[0], marks[1], marks[2],
                        np.full(count + 1, -7, np.int32), np.full(count + 1, 99, np.int64), flags)
        index = np.arange(count).reshape(cells)
        rows, cols = [], []
        for c in range(3):
            for cell in np.ndindex(*cells):
                up = list(cell)
                if cell[c] + 1 < cells[c]:
                    up[c] += 1
                elif periodic[c] and cells[c] > 1:
                    up[c] = 0
                else:
                    continue
                if not forced[c][tuple(up)]:
                    rows.append(index[cell])
                    cols.append(index[tuple(up)])
        graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(count, count))
        labels = connected_components(graph, directed=False)[1]
        sizes = np.bincount(labels)
        kept = np.flatnonzero(flags == 0)
        assert np.unique(labels[kept]).size == 1 and kept.size == sizes.max()
        checked += 1
