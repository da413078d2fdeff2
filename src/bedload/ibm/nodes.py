"""Where the nodes of one staggered set sit, and which of them each particle touches.

A ``NodeSet`` is the geometry of one velocity component (or of the cell centres) of a MAC grid,
given explicitly so the IBM adapts to any array layout: node (i, j, k) sits at
((i + o0) h, (j + o1) h, (k + o2) h) and is stored at ``array[i + g0, j + g1, k + g2]``.
``Markers`` lists, per touched node, the particle, its solid fraction α_p and the separation r
(see ``bedload.ibm._kernels`` for the profile and the periodic images).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bedload.ibm import _kernels


@dataclass(frozen=True)
class NodeSet:
    """Geometry of one staggered node set: spacing, offset (cells), counts, periodicity, ghosts."""

    h: float
    offset: tuple[float, float, float]
    count: tuple[int, int, int]
    periodic: tuple[bool, bool, bool]
    ghost: tuple[int, int, int] = (0, 0, 0)

    @property
    def offset_array(self) -> np.ndarray:
        return np.asarray(self.offset, dtype=np.float64)

    @property
    def count_array(self) -> np.ndarray:
        return np.asarray(self.count, dtype=np.int64)

    @property
    def periodic_array(self) -> np.ndarray:
        return np.asarray(self.periodic, dtype=np.bool_)

    @property
    def ghost_array(self) -> np.ndarray:
        return np.asarray(self.ghost, dtype=np.int64)

    def positions(self, axis: int) -> np.ndarray:
        """Node coordinates along ``axis`` (without ghosts)."""
        return (np.arange(self.count[axis]) + self.offset[axis]) * self.h


@dataclass(frozen=True)
class Markers:
    """The (node, particle, α_p, r) entries of all particles on one node set.

    ``idx`` (M, 3) node indices, ``node`` (M,) flat index in the array of ``shape``.
    """

    nodes: NodeSet
    shape: tuple[int, int, int]
    idx: np.ndarray
    node: np.ndarray
    part: np.ndarray
    alpha: np.ndarray
    r: np.ndarray

    @property
    def size(self) -> int:
        return int(self.part.shape[0])


def build_markers(nodes: NodeSet, centres: np.ndarray, radii: np.ndarray, thickness: float,
                  shape: tuple[int, int, int] | None = None) -> Markers:
    """Marker entries of spheres ``centres`` (P, 3) with ``radii`` (P,) and transition ``thickness``
    on an array of ``shape`` (default: the node counts plus the ghosts on both sides)."""
    idx, part, alpha, r = _kernels.marker_entries(
        np.ascontiguousarray(centres, dtype=np.float64),
        np.ascontiguousarray(radii, dtype=np.float64),
        float(thickness), float(nodes.h), nodes.offset_array, nodes.count_array,
        nodes.periodic_array,
    )
    interior = _off_boundary(nodes, idx)
    if not interior.all():
        idx, part, alpha, r = idx[interior], part[interior], alpha[interior], r[interior]
    if shape is None:
        shape = tuple(c + 2 * g for c, g in zip(nodes.count, nodes.ghost))
    node = _kernels.flat_nodes(idx, nodes.ghost_array, np.asarray(shape, dtype=np.int64))
    return Markers(nodes, tuple(shape), idx, node, part, alpha, r)


def _off_boundary(nodes: NodeSet, idx: np.ndarray) -> np.ndarray:
    """False for the entries on the boundary of a bounded axis (offset 0: the first and last node
    of the wall-normal velocity component lie on the walls). The boundary condition fixes those
    values, so the forcing cannot change them; a force there would only enter the particle's
    load (−∫f) as a spurious term growing like 1/Δt_k while a shell overlaps a wall."""
    keep = np.ones(idx.shape[0], dtype=bool)
    for a in range(3):
        if not nodes.periodic[a] and nodes.offset[a] == 0.0:
            keep &= (idx[:, a] > 0) & (idx[:, a] < nodes.count[a] - 1)
    return keep


def solid_fraction(markers: Markers) -> np.ndarray:
    """α_IBM = min(1, Σ_p α_p) on an array of ``markers.shape``."""
    out = np.zeros(markers.shape)
    flat = out.reshape(-1)
    _kernels.set_fraction(markers.node, markers.alpha, flat)
    _kernels.cap_fraction(markers.node, flat)
    return out
