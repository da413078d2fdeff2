"""Optional normal lubrication force of Appendix D, eq. (D1) (off by default, as in the paper).

Two forms (docs/ibm.md, "Lubrication"):

- the paper's: eq. (D1) in full wherever 0 <= δ_n <= R/2 (``cutoff = None``);
- the resolved-gap correction (``cutoff = δ_c``, a gap the grid still resolves, e.g. Δx): only
  the part of the lubrication force the grid misses below δ_c, eq. (D1) less its value at δ_c,
  for 0 <= δ_n <= δ_c, continuous (zero) at δ_c — the practice of Breugem (2010), Kempe &
  Fröhlich (2012) and Costa et al. (2015). With the immersed boundary resolving the squeeze
  flow above ~Δx, the full law on top of it counts the film's dissipation twice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bedload.dem import _lubrication_kernels as _kernels

PAPER_ROUGHNESS = 4e-4
"""η_e / R of Appendix D."""
PAIR_SKIN = 0.1
"""Skin of ``CandidatePairs`` in largest grain diameters (the DEM neighbour list's)."""


@dataclass(frozen=True)
class Lubrication:
    """Eq. (D1) between close grains and between grains and the plane walls normal to y.

    ``walls``: the y positions of the bottom and top walls (None where the axis is periodic).
    ``cutoff``: None for the paper's form, else the gap δ_c of the resolved-gap correction.
    """

    viscosity: float
    roughness: float = PAPER_ROUGHNESS
    box: tuple[float, float, float] = (1.0, 1.0, 1.0)
    periodic: tuple[bool, bool, bool] = (True, True, True)
    walls: tuple[float, float] | None = None
    cutoff: float | None = None

    def reach(self, radii: np.ndarray) -> float:
        """The largest surface gap at which the force acts: δ_c, or R/2 of the largest grains."""
        return float(self.cutoff) if self.cutoff is not None else 0.5 * float(np.max(radii))

    def law_arguments(self) -> dict[str, object]:
        """The law's keyword arguments of the pair kernels (``_lubrication_kernels``)."""
        # the kernels read cutoff <= 0 as the paper's range R/2 (without subtraction)
        cutoff, subtract = (0.0, False) if self.cutoff is None else (float(self.cutoff), True)
        return dict(
            viscosity=self.viscosity, roughness=self.roughness, box=np.asarray(self.box, float),
            periodic=np.asarray(self.periodic, np.bool_), cutoff=cutoff, subtract=subtract,
        )

    def wall_arguments(self) -> dict[str, np.ndarray]:
        """The walls' keyword arguments of ``_lubrication_kernels.advance_lubricated``: their y
        and sides (+1 the bottom, −1 the top)."""
        walls = () if self.walls is None else tuple(float(w) for w in self.walls)
        return dict(lub_walls=np.asarray(walls, float),
                    lub_sides=np.asarray((1, -1)[:len(walls)], np.int64))

    def forces(self, positions: np.ndarray, velocities: np.ndarray, radii: np.ndarray,
               pairs: np.ndarray | None = None) -> np.ndarray:
        """Lubrication force on each sphere; ``pairs`` (M, 2) candidate pairs (None: all pairs)."""
        count = positions.shape[0]
        if pairs is None:
            i, j = np.triu_indices(count, 1)
            pairs = np.stack([i, j], axis=1).astype(np.int64)
        law = self.law_arguments()
        out = np.zeros((count, 3))
        _kernels.lubrication_forces(
            positions=positions, velocities=velocities, radii=radii,
            pairs=np.ascontiguousarray(pairs, dtype=np.int64), force=out, **law,
        )
        walls = self.wall_arguments()
        for wall, side in zip(walls["lub_walls"], walls["lub_sides"], strict=True):
            _kernels.wall_lubrication_forces(
                positions=positions, velocities=velocities, radii=radii, axis=1,
                wall=float(wall), side=int(side), viscosity=law["viscosity"],
                roughness=law["roughness"], cutoff=law["cutoff"], subtract=law["subtract"],
                force=out,
            )
        return out


def pair_contacts(lubrication: Lubrication, positions: np.ndarray, velocities: np.ndarray,
                  radii: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The lubrication pairs in range as contacts of the DEM's contact list
    (``DemSystem.contact_moment``): their per-grain moment (N, 3, 3), M_p = Σ f ⊗ a_p n with
    the force acting at the middle of the gap (a_p = R_p + δ/2 along n from grain p), and the
    list ``pairs`` (K, 2), ``force`` (K, 3) on the first grain, ``branch`` (K, 3) x_j − x_i.
    The walls' lubrication is not listed."""
    count = pairs.shape[0]
    active = np.zeros(count, dtype=np.bool_)
    force, branch = np.zeros((count, 3)), np.zeros((count, 3))
    _kernels.lubrication_pair_forces(
        positions=positions, velocities=velocities, radii=radii,
        pairs=np.ascontiguousarray(pairs, dtype=np.int64), active=active, force=force,
        branch=branch, **lubrication.law_arguments())
    pairs, force, branch = pairs[active], force[active], branch[active]
    dist = np.linalg.norm(branch, axis=1)
    normal = branch / dist[:, None]
    i, j = pairs[:, 0], pairs[:, 1]
    half_gap = 0.5 * (dist - radii[i] - radii[j])
    moment = np.zeros((positions.shape[0], 3, 3))
    for grain, arm in ((i, radii[i] + half_gap), (j, radii[j] + half_gap)):
        # grain j: (−f) ⊗ (−a_j n)
        np.add.at(moment, grain, force[:, :, None] * (arm[:, None] * normal)[:, None, :])
    return moment, {"pairs": pairs, "force": force, "branch": branch}


class CandidatePairs:
    """The pairs a ``Lubrication`` can act on, as a Verlet list: every pair whose surface gap is
    below ``reach + skin`` when the list is built, rebuilt once a grain has moved more than
    ``skin``/2 since (two grains closing on each other then cover at most the skin, so no pair
    within ``reach`` is missed). Listed in ``np.triu_indices`` order: the force kernel skips
    the pairs out of reach, so the sum over this list has the bits of the sum over all pairs.
    """

    def __init__(self, reach: float, skin: float, box: tuple[float, float, float],
                 periodic: tuple[bool, bool, bool]):
        self.reach, self.skin = float(reach), float(skin)
        self.box = np.asarray(box, dtype=float)
        self.periodic = np.asarray(periodic, dtype=bool)
        self._built_at: np.ndarray | None = None
        self._pairs = np.zeros((0, 2), np.int64)
        self.builds = 0
        """How many times the list was built (the tests read it)."""

    @property
    def listed_at(self) -> np.ndarray:
        """The positions the list was built at (call ``pairs`` first)."""
        assert self._built_at is not None
        return self._built_at

    def pairs(self, positions: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """(M, 2) candidate pairs for ``positions`` (rebuilt if a grain moved too far)."""
        if (self._built_at is None or self._built_at.shape != positions.shape
                or np.max(np.sum((positions - self._built_at) ** 2, axis=1)) > (0.5 * self.skin) ** 2):
            self._build(positions, radii)
        return self._pairs

    def _build(self, positions: np.ndarray, radii: np.ndarray) -> None:
        i, j = np.triu_indices(positions.shape[0], 1)
        d = positions[j] - positions[i]
        d[:, self.periodic] -= self.box[self.periodic] * np.round(d[:, self.periodic] / self.box[self.periodic])
        gap = np.sqrt(np.einsum("ij,ij->i", d, d)) - radii[i] - radii[j]
        near = gap < self.reach + self.skin
        self._pairs = np.ascontiguousarray(np.stack([i[near], j[near]], axis=1), dtype=np.int64)
        self._built_at = np.array(positions, dtype=float)
        self.builds += 1
