"""The Verlet neighbour list (built with cell lists) and the contact histories it carries.

Rebuild rule (never misses a contact): pairs whose surface gap is below ``skin`` are listed;
the list is rebuilt when the two largest displacements since the build sum to ``skin`` or
more (``bedload.dem._kernels._needs_rebuild``), checked every step on the predicted positions.
The tangential spring history of each open contact lives in the list, aligned with its pairs,
and is carried over to the new list at a rebuild.
"""

from __future__ import annotations

import math

import numpy as np

from bedload.dem._kernels import FREE, STATUS_OK, build_neighbour_list
from bedload.errors import SimulationBlowup


class NeighbourList:
    """Flat arrays of pairs (i < j, sorted), spring histories and contact states."""

    def __init__(self, n: int, radius: np.ndarray, skin: float):
        self.skin = float(skin)
        rmin = float(radius.min())
        cut = 2.0 * float(radius.max()) + self.skin
        # Pairs per grain stay below the number of grain centres packed in a sphere of
        # radius ``cut`` (densest packing 0.74), halved because pairs are stored once.
        per_grain = max(8, math.ceil(0.5 * 0.75 * (cut / rmin) ** 3) + 4)
        self._allocate(per_grain * n + 16)
        self.ref_pos = np.full((n, 3), np.inf)  # forces a build on the first step
        self.count = np.zeros(1, dtype=np.int64)

    def _allocate(self, capacity: int) -> None:
        self.i = np.zeros(capacity, dtype=np.int64)
        self.j = np.zeros(capacity, dtype=np.int64)
        self.mstar = np.zeros(capacity)
        self.hist = np.zeros((capacity, 6))  # xi and the last slip velocity
        self.state = np.zeros(capacity, dtype=np.int8)

    @property
    def capacity(self) -> int:
        return self.i.shape[0]

    def grow(self) -> None:
        """Double the capacity, keeping the pairs in use."""
        old = (self.i, self.j, self.mstar, self.hist, self.state)
        m = int(self.count[0])
        if 2 * self.capacity > 64 * self.ref_pos.shape[0] + 64:
            raise SimulationBlowup("neighbour list overflow: grains overlap far too much")
        self._allocate(2 * self.capacity)
        for new, was in zip((self.i, self.j, self.mstar, self.hist, self.state), old, strict=False):
            new[:m] = was[:m]

    def build(self, pos: np.ndarray, radius: np.ndarray, mass: np.ndarray, kind: np.ndarray,
              lx: float, lz: float) -> None:
        """Rebuild now (wraps periodic coordinates into the box)."""
        while build_neighbour_list(pos=pos, radius=radius, mass=mass, kind=kind,
                                   ref_pos=self.ref_pos, nb_i=self.i, nb_j=self.j,
                                   nb_mstar=self.mstar, nb_hist=self.hist, nb_state=self.state,
                                   nb_count=self.count, lx=lx, lz=lz, skin=self.skin) != STATUS_OK:
            self.grow()

    def state_dict(self) -> dict[str, np.ndarray]:
        m = int(self.count[0])
        return {"i": self.i[:m].copy(), "j": self.j[:m].copy(), "hist": self.hist[:m].copy(),
                "state": self.state[:m].copy(), "ref_pos": self.ref_pos.copy(),
                "skin": self.skin}

    def load_state_dict(self, state: dict[str, np.ndarray], mass: np.ndarray,
                        kind: np.ndarray) -> None:
        m = int(np.asarray(state["i"]).shape[0])
        while self.capacity < m:
            self._allocate(2 * self.capacity)
        self.skin = float(state["skin"])
        self.i[:m] = state["i"]
        self.j[:m] = state["j"]
        self.hist[:m] = state["hist"]
        self.state[:m] = state["state"]
        self.ref_pos[:] = state["ref_pos"]
        self.count[0] = m
        self.set_pair_masses(mass, kind)

    def set_pair_masses(self, mass: np.ndarray, kind: np.ndarray) -> None:
        """Recompute the reduced mass m* of every listed pair (``_kernels.pair_mass``) from
        ``mass``, keeping pairs and spring histories (a restart; a new integration mass)."""
        m = int(self.count[0])
        i, j = self.i[:m], self.j[:m]
        both = (kind[i] == FREE) & (kind[j] == FREE)
        self.mstar[:m] = np.where(both, mass[i] * mass[j] / (mass[i] + mass[j]),
                                  np.where(kind[i] == FREE, mass[i], mass[j]))
