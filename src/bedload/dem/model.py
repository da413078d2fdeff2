"""``DemModel``: a ``DemSystem`` run as a ``bedload.simulation.Model``, and its run-file output.

A DEM-only run has no CFL limit of its own: one model time step (``[run] dt_max``) is a block
of DEM steps of t_col/50 done in one compiled call (``DemSystem.advance``), so output and
checks happen between blocks.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bedload.dem.system import DemSystem


class DemModel:
    """The ``Model`` protocol around a ``DemSystem`` (time, stepping, health, state)."""

    MAX_OVERLAP = 0.05  # health limit on the overlap, in mean diameters

    def __init__(self, system: DemSystem):
        self.system = system
        self.iteration = 0

    @property
    def time(self) -> float:
        return self.system.time

    @time.setter
    def time(self, value: float) -> None:
        self.system.time = value

    def time_step(self, dt: float) -> None:
        start = self.time
        self.system.advance(dt)
        # the model's clock is the sum of its steps: the DEM clock sums thousands of sub-steps
        # and ends some 1e-11 off, which the next step landing on an output time would make up
        # with a remnant DEM sub-step (a Gear step far shorter than the others spoils the jerk)
        self.time = start + dt
        self.iteration += 1

    def stable_dt(self) -> float:
        return math.inf

    def health(self) -> str | None:
        p = self.system.particles
        if not (np.all(np.isfinite(p.position)) and np.all(np.isfinite(p.velocity))):
            return "non-finite grain position or velocity"
        overlap = self.system.max_overlap()
        if overlap > self.MAX_OVERLAP:
            return (f"grain overlap {overlap:.3g} d exceeds {self.MAX_OVERLAP} d "
                    "(t_col too long for these impact speeds?)")
        return None

    def state(self) -> dict[str, Any]:
        return {"dem": self.system.state(), "iteration": self.iteration}

    def load_state(self, state: dict[str, Any]) -> None:
        self.system.load_state(state["dem"])
        self.iteration = int(state["iteration"])

    def diagnostics(self) -> dict[str, float]:
        """Kinetic energies, granular flux q = sum V_p u_px / (Lx Lz), overlap, contacts."""
        system = self.system
        kt, kr = system.kinetic_energy()
        counts = system.contact_counts()
        return {
            "kinetic_energy": kt,
            "rotational_energy": kr,
            "q": system.grain_flux(),
            "max_overlap": system.max_overlap(),
            "contacts": float(counts["sticking"] + counts["sliding"]),
            "sliding_contacts": float(counts["sliding"]),
            "dem_steps": float(system.counters[0]),
        }

    # ------------------------------------------------------------------ run files
    SERIES = ("kinetic_energy", "rotational_energy", "q", "max_overlap", "contacts",
              "sliding_contacts", "dem_steps")

    def snapshot_layout(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """(per-snapshot datasets, ragged contact-list columns) for the run-file writer."""
        n = self.system.particles.n
        vec = ((n, 3), "f8")
        snapshots = {
            "particles/position": vec, "particles/velocity": vec, "particles/omega": vec,
            "particles/force_hydro": vec, "particles/torque_hydro": vec,
            "particles/stresslet": ((n, 3, 3), "f8"),
            "particles/contact_moment": ((n, 3, 3), "f8"),
        }
        ragged = {"contacts": {"pairs": ((2,), "i8"), "force": ((3,), "f8"),
                               "branch": ((3,), "f8")}}
        return snapshots, ragged

    def snapshot(self) -> dict[str, np.ndarray]:
        """Particle state, contact moments and the contact list now (dry: no hydrodynamic
        load, so force_hydro, torque_hydro and stresslet are zero)."""
        p = self.system.particles
        moment, contacts = self.system.contact_moment()
        zeros = np.zeros((p.n, 3))
        return {
            "particles/position": p.position.copy(), "particles/velocity": p.velocity.copy(),
            "particles/omega": p.omega.copy(), "particles/force_hydro": zeros,
            "particles/torque_hydro": zeros, "particles/stresslet": np.zeros((p.n, 3, 3)),
            "particles/contact_moment": moment,
            "contacts/pairs": contacts["pairs"], "contacts/force": contacts["force"],
            "contacts/branch": contacts["branch"],
        }

    def static(self) -> dict[str, np.ndarray]:
        p = self.system.particles
        return {"particles/diameter": p.diameter.copy(), "particles/mobile": p.mobile}
