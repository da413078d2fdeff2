"""The immersed boundary of one staggered grid: markers, forcing (eq. 3), load integrals.

``ImmersedBoundary`` holds the markers of the three velocity components and of the cell
centres for the current particle positions. Per forcing subloop it adds the body force of
eq. (3) to the force arrays and sums, per particle, the force, torque and moment of that body
force (``ForcingSums``); after the substep it integrates the change of the fluid velocity inside
each particle (``field_moments``) and the stress (``stress_integral``), from which
``bedload.ibm.loads`` assembles eqs. (6)–(7) and the stresslet.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bedload.grid import Grid
from bedload.ibm import _kernels
from bedload.ibm.nodes import MarkerBuilder, Markers, NodeSet, overlap_images, solid_fraction


@dataclass
class ForcingSums:
    """Per-particle sums of the IBM body force density over a substep: ∫f, ∫r×f, ∫f⊗r."""

    force: np.ndarray
    torque: np.ndarray
    moment: np.ndarray

    @classmethod
    def zeros(cls, count: int) -> ForcingSums:
        return cls(np.zeros((count, 3)), np.zeros((count, 3)), np.zeros((count, 3, 3)))


@dataclass
class FieldMoments:
    """Per-particle α_p-weighted integrals of a velocity field: ∫u, ∫r×u, ∫u⊗r."""

    integral: np.ndarray
    angular: np.ndarray
    moment: np.ndarray


def _flat(array: np.ndarray) -> np.ndarray:
    """A flat view (never a copy: the kernels write through it)."""
    if not array.flags.c_contiguous:
        raise ValueError("the IBM needs C-contiguous field arrays")
    return array.reshape(-1)


class ImmersedBoundary:
    """Markers and solid fractions of spheres on the three velocity node sets and the centres.

    ``shapes`` are the array shapes (ghosts included) of the u, v, w arrays and of the
    cell-centre arrays; ``thickness`` is Δ_α (the paper: 1.3 Δx). ``place`` builds the markers
    of the three velocity sets (what the time step needs); those of the centres (stress
    integral, planes) and the solid fractions ``alpha`` are built on first use after a
    ``place``, in O(entries) plus the zeroing of the arrays.
    """

    def __init__(self, velocity_nodes: tuple[NodeSet, NodeSet, NodeSet], centre_nodes: NodeSet,
                 shapes: tuple[tuple[int, int, int], ...], thickness: float):
        self.velocity_nodes = velocity_nodes
        self.centre_nodes = centre_nodes
        self.shapes = tuple(tuple(s) for s in shapes)
        self.thickness = float(thickness)
        self.sets = (*velocity_nodes, centre_nodes)
        self._builders = [MarkerBuilder(nodes, shape, self.thickness)
                          for nodes, shape in zip(self.sets, self.shapes, strict=False)]
        self.markers: list[Markers] = []
        self._centre_markers: Markers | None = None
        self._alpha: list[np.ndarray] | None = None
        self._images: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.count = 0
        self.radii = np.zeros(0)
        self.positions = np.zeros((0, 3))
        self._scratch = [np.zeros(int(np.prod(s))) for s in self.shapes[:3]]
        self._marks = [np.zeros(int(np.prod(s)), np.int8) for s in self.shapes[:3]]
        self._kept: list[np.ndarray] | None = None  # the nodes the last ``carry_force`` kept
        self._cell_flags = np.zeros(0, np.int8)
        self._parent = np.zeros(0, np.int32)  # the enclosed-fluid fill's work arrays
        self._size = np.zeros(0, np.int64)

    def place(self, positions: np.ndarray, radii: np.ndarray) -> bool:
        """Markers of the velocity node sets for spheres at ``positions`` (copied); True if
        they were rebuilt.

        Spheres exactly where the last call put them (a fixed bed, a fixed array) keep their
        markers: the build is deterministic, so skipping it changes no bit.
        """
        if (self.markers and positions.shape == self.positions.shape
                and np.array_equal(positions, self.positions) and np.array_equal(radii, self.radii)):
            return False
        self.count = int(positions.shape[0])
        self.positions = np.array(positions, dtype=np.float64)
        self.radii = np.array(radii, dtype=np.float64)
        self._images = overlap_images(self.velocity_nodes[0], self.positions, self.radii, self.thickness)
        self.markers = [b.build(self.positions, self.radii, self._images) for b in self._builders[:3]]
        self._centre_markers = None
        self._alpha = None
        return True

    @property
    def centre_markers(self) -> Markers:
        """Markers of the cell centres for the last ``place`` (built on first use)."""
        if self._centre_markers is None:
            self._centre_markers = self._builders[3].build(self.positions, self.radii, self._images)
        return self._centre_markers

    @property
    def alpha(self) -> list[np.ndarray]:
        """α_IBM = min(1, Σ_p α_p) of the u, v, w and centre node sets for the last ``place``."""
        if self._alpha is None:
            self._alpha = [solid_fraction(m) for m in (*self.markers, self.centre_markers)]
        return self._alpha

    def add_forcing(
        self,
        predictor: Sequence[np.ndarray],
        velocity: np.ndarray,
        omega: np.ndarray,
        dt: float,
        force: Sequence[np.ndarray],
        sums: ForcingSums,
        cap: float = 1.0,
    ) -> None:
        """Add f of eq. (3) for predictor ``predictor`` (u, v, w) into ``force``; sum it in ``sums``.

        Particles listed with ``velocity``/``omega`` (P, 3) in the order of ``place``; ``dt`` is the
        RK substep length α_k Δt. ``cap`` sets eq. (3)'s leading α: 1 keeps it, 0 leaves it out
        (the converged forcing's ``increment = "full"``), between them α/cap at most 1
        (``"capped"``; ``_kernels.ibm_forcing``). All arrays C-contiguous.
        """
        velocity = np.ascontiguousarray(velocity, dtype=np.float64)
        omega = np.ascontiguousarray(omega, dtype=np.float64)
        for c, m in enumerate(self.markers):
            n, sh = m.nodes, m.shared
            _kernels.ibm_forcing(
                field=_flat(predictor[c]), component=c, centres=m.centres, radii=m.radii,
                h=float(n.h), offset=n.offset_array, n=n.count_array, periodic=n.periodic_array,
                ghost=n.ghost_array, shape=m.shape_array, chunks=m.chunks, rows=m.rows,
                row_entry=m.row_entry, row_shell=m.row_shell, row_range=m.row_range,
                row_shared=m.row_shared, shell=m.shell, code=m.code, kind=m.kind,
                sh_part=sh.part, sh_node=sh.node, sh_r=sh.r, sh_interp=sh.interp,
                sh_neighbour=sh.neighbour, sh_share=sh.share, sh_total=sh.total,
                velocity=velocity, omega=omega, dt=float(dt), cap=float(cap),
                cell_volume=n.h ** 3, scratch=self._scratch[c], force=_flat(force[c]),
                sum_force=sums.force, sum_torque=sums.torque, sum_moment=sums.moment,
            )

    def carry_force(self, force: Sequence[np.ndarray], grid: Grid,
                    enclosed_fluid: bool = False) -> np.ndarray:
        """For the converged forcing after a ``place``: zero the carried force ``force`` (u, v, w
        arrays) at every node no marker lists, and return the cells all six of whose faces are
        forced (α_IBM > 0) as flat indices, ascending, into an array of the grid's ``cells``
        shape; with ``enclosed_fluid`` every cell that forced faces cut off from the largest
        body of fluid (the grains' insides and the pores they close). Their divergence is fixed
        by the forcing's targets, so the projection must not also ask it to vanish (the mass
        source, ``FluidModel.set_mass_source_cells``).

        ``force`` may hold a force only at the nodes the previous call kept (anywhere before
        the first call): only those are visited (``_kernels.carry_force``, one kernel since both
        parts need the markers' nodes)."""
        if self._cell_flags.size != grid.n_cells:
            self._cell_flags = np.zeros(grid.n_cells, np.int8)
        if enclosed_fluid and self._parent.size != grid.n_cells + 1:
            self._parent = np.zeros(grid.n_cells + 1, np.int32)
            self._size = np.zeros(grid.n_cells + 1, np.int64)
        flat = [_flat(f) for f in force]
        kept = self._kept if self._kept is not None else [np.arange(f.size) for f in flat]
        u, v, w = self.markers
        *self._kept, enclosed = _kernels.carry_force(
            cells=np.asarray(grid.cells, dtype=np.int64), periodic=u.nodes.periodic_array,
            ghost=np.array([m.nodes.ghost_array for m in self.markers]),
            shape=np.array([m.shape_array for m in self.markers]),
            rows_u=u.rows, row_range_u=u.row_range, rows_v=v.rows, row_range_v=v.row_range,
            rows_w=w.rows, row_range_w=w.row_range, force_u=flat[0], force_v=flat[1],
            force_w=flat[2], kept_u=kept[0], kept_v=kept[1], kept_w=kept[2],
            mark_u=self._marks[0], mark_v=self._marks[1], mark_w=self._marks[2],
            flags=self._cell_flags, enclosed_fluid=enclosed_fluid, parent=self._parent,
            size=self._size)
        return enclosed

    def add_increment(self, increment: Sequence[np.ndarray], predictor: Sequence[np.ndarray],
                      force: Sequence[np.ndarray], dt: float) -> None:
        """The converged forcing's increment ``increment`` (u, v, w arrays, from ``add_forcing``)
        applied at the marker nodes: ũ += Δt_k f_inc into
        ``predictor``, f_c += f_inc into ``force``; ``increment`` is left zero
        (``_kernels.add_increment``). Every marker node is an unknown of its component (the
        wall nodes are never markers, ``_kernels._index_range``)."""
        for c, m in enumerate(self.markers):
            _kernels.add_increment(
                increment=_flat(increment[c]), field=_flat(predictor[c]), force=_flat(force[c]),
                dt=float(dt), rows=m.rows, row_range=m.row_range, ghost=m.nodes.ghost_array,
                shape=m.shape_array)

    def force_sums(self, force: Sequence[np.ndarray], sums: ForcingSums) -> None:
        """Add each grain's share of the body force ``force`` (u, v, w arrays) to ``sums``: ∫f,
        ∫r×f, ∫f⊗r over its marker nodes, a node shared by several grains split α_p/Σα as the
        forcing splits it (``add_forcing``)."""
        self._add_moments(force, True, sums.force, sums.torque, sums.moment)

    def field_moments(self, fields: Sequence[np.ndarray]) -> FieldMoments:
        """∫α_p u dv, ∫α_p r×u dv and ∫α_p u⊗r dv per particle of the velocity ``fields``."""
        out = FieldMoments(np.zeros((self.count, 3)), np.zeros((self.count, 3)),
                           np.zeros((self.count, 3, 3)))
        self._add_moments(fields, False, out.integral, out.angular, out.moment)
        return out

    def _add_moments(self, fields: Sequence[np.ndarray], shares: bool,
                     integral: np.ndarray, angular: np.ndarray, moment: np.ndarray) -> None:
        """``_kernels.add_field_moments`` of the u, v, w ``fields`` on their markers, each entry
        weighted by α_p, or with ``shares`` by the grain's share of its node's force."""
        for c, m in enumerate(self.markers):
            n = m.nodes
            _kernels.add_field_moments(
                field=_flat(fields[c]), component=c, centres=m.centres, h=float(n.h),
                offset=n.offset_array, ghost=n.ghost_array, shape=m.shape_array, chunks=m.chunks,
                rows=m.rows, row_entry=m.row_entry, row_range=m.row_range, weight=m.weight,
                shares=shares, kind=m.kind, sh_part=m.shared.part, sh_share=m.shared.share,
                cell_volume=n.h ** 3, integral=integral, angular=angular, moment=moment,
            )

    def stress_integral(self, fields: Sequence[np.ndarray], pressure: np.ndarray,
                        viscosity: float, pressure_scale: float = 1.0) -> np.ndarray:
        """∫α_p σ dv per particle, σ = −s p I + η(∇u + ∇uᵀ) evaluated at the cell centres.

        ``fields`` (u, v, w) laid out as ``velocity_nodes``, ``pressure`` as ``centre_nodes``;
        ``pressure_scale`` s = ρ_f for a kinematic pressure (p / ρ_f).
        """
        m = self.centre_markers
        out = np.zeros((self.count, 3, 3))
        ghosts = np.array([n.ghost for n in self.velocity_nodes], dtype=np.int64)
        counts = np.array([n.count for n in self.velocity_nodes], dtype=np.int64)
        centres = self.centre_nodes
        _kernels.add_stress_integral(
            u=fields[0], v=fields[1], w=fields[2], ghosts=ghosts, counts=counts,
            periodic=centres.periodic_array, pressure=pressure, pressure_ghost=centres.ghost_array,
            pressure_scale=float(pressure_scale), h=centres.h, viscosity=float(viscosity),
            rows=m.rows, row_entry=m.row_entry, row_range=m.row_range, weight=m.weight, out=out,
        )
        return out
