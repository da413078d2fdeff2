"""``DemSystem``: grains, walls, contact law and neighbour list, advanced by the Gear scheme.

This is the object the coupling uses (docs/dem.md, "Coupling API"):

- ``step(dt, external_force, external_torque)``: one Gear step of any dt <= dt_dem;
- ``advance(duration, external_force, external_torque)``: as many steps of dt_dem as fit in
  ``duration`` and one shorter remainder step, in one compiled call, the external load held
  fixed (the subcycles of one fluid substep);
- ``advance_lubricated(...)``: the same with the lubrication force of Appendix D re-evaluated
  before every step (``bedload.dem.lubrication``);
- ``contact_moment()``: per-grain contact moment and the contact list at the current state;
- ``set_virtual_mass(mass)``: integrate the grains with an extra inertia (the coupling's
  virtual-mass stabilisation, docs/coupling.md); gravity keeps acting on the true mass;
- ``state()`` / ``load_state()``: everything an exact restart needs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from bedload.dem import _kernels as K
from bedload.dem import _lubrication_kernels as LK
from bedload.dem.contacts import ContactLaw
from bedload.dem.lubrication import CandidatePairs, Lubrication
from bedload.dem.neighbours import NeighbourList
from bedload.dem.particles import Particles
from bedload.dem.walls import FlatWall, wall_arrays
from bedload.errors import ConfigError


class DemSystem:
    """Soft-sphere DEM of ``particles`` in a box periodic in x and z (period 0 = not periodic).

    ``steps_per_contact``: dt_dem = t_col / steps_per_contact (the paper: 50).
    ``skin``: neighbour-list skin as a surface gap (in length units).
    """

    def __init__(
        self,
        particles: Particles,
        law: ContactLaw,
        gravity: Sequence[float] = (0.0, -1.0, 0.0),
        period_x: float = 0.0,
        period_z: float = 0.0,
        walls: Sequence[FlatWall] = (),
        steps_per_contact: float = 50.0,
        skin: float | None = None,
    ):
        self.particles = particles
        self.law = law
        self.gravity = np.array(gravity, dtype=np.float64)
        self.period_x = float(period_x)
        self.period_z = float(period_z)
        self.walls = tuple(walls)
        self.wall_y, self.wall_dir, self.wall_vel = wall_arrays(self.walls)
        self.dt_dem = law.dt(steps_per_contact)
        n = particles.n
        dmax = float(particles.diameter.max())
        self.neighbours = NeighbourList(n, particles.radius, 0.1 * dmax if skin is None else skin)
        cut = dmax + self.neighbours.skin
        for name, period in (("x", self.period_x), ("z", self.period_z)):
            if 0.0 < period < 2.0 * cut:
                raise ConfigError(
                    f"period in {name} = {period:g} is shorter than twice the neighbour cut-off "
                    f"{cut:g} (largest diameter + skin)"
                )
        self.wall_hist = np.zeros((n, len(self.walls), 6))
        self.wall_state = np.zeros((n, len(self.walls)), dtype=np.int8)
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        self._zero = np.zeros((n, 3))
        # the external load of the last step: a new load shifts the Gear history (_set_external)
        self.external_force = np.zeros((n, 3))
        self.external_torque = np.zeros((n, 3))
        self.counters = np.zeros(2, dtype=np.int64)  # [steps, list rebuilds]
        # the inertia the integrator and the contact law see (``set_virtual_mass``)
        self.virtual_mass = np.zeros(n)
        self.integration_mass = particles.mass.copy()
        self.integration_inertia = particles.inertia.copy()
        # velocity damping rate of the dry bed preparation (``packing.settle``); 0 otherwise
        self.damping = 0.0
        self._clock = np.zeros(1)
        self.initialise_accelerations()

    @property
    def time(self) -> float:
        return float(self._clock[0])

    @time.setter
    def time(self, value: float) -> None:
        self._clock[0] = value

    # ------------------------------------------------------------------ stepping
    def set_virtual_mass(self, mass: np.ndarray) -> None:
        """Integrate grain p with the mass m_p + m_v,p and the moment of inertia
        I_p (1 + m_v,p/m_p): a grain of density ρ_p (1 + m_v/m_p) to the integrator and to the
        contact law, whose stiffness and damping scale with the pair's mass, so collision time
        and restitution keep their set values; gravity still acts on m_p only (the kernels' m g
        is corrected by −m_v g in the external load). The caller supplies the matching
        right-hand side (the coupling's m_v × the explicit acceleration estimate). The Gear
        history is kept: it equals the new right-hand side when that estimate is the current
        acceleration."""
        p = self.particles
        mass = np.ascontiguousarray(mass, dtype=np.float64)
        if mass.shape != (p.n,) or np.any(mass < 0.0) or not np.all(np.isfinite(mass)):
            raise ValueError(f"virtual mass must be {p.n} finite values >= 0")
        self.virtual_mass = mass.copy()
        self.integration_mass = p.mass + mass
        self.integration_inertia = p.inertia * (self.integration_mass / p.mass)
        self.neighbours.set_pair_masses(self.integration_mass, p.kind)

    def _kernel_external_force(self) -> np.ndarray:
        """The held external force plus −m_v g, so that gravity acts on the true mass."""
        if not self.virtual_mass.any():
            return self.external_force
        return self.external_force - self.virtual_mass[:, None] * self.gravity[None, :]

    def initialise_accelerations(self) -> None:
        """Start the Gear history from the forces of the current state (jerks zero)."""
        p = self.particles
        self.neighbours.build(p.position, p.radius, self.integration_mass, p.kind, self.period_x,
                              self.period_z)
        self._forces(0.0, self._kernel_external_force(), self.external_torque)
        free = p.kind == K.FREE
        p.acceleration[free] = self.force[free] / self.integration_mass[free, None]
        p.omega_dot[free] = self.torque[free] / self.integration_inertia[free, None]
        p.jerk[:] = 0.0
        p.omega_ddot[:] = 0.0

    def set_kind(self, kind: np.ndarray) -> None:
        """Change which grains are free, fixed or prescribed (hold a bed, release it).

        Grains that stop being free lose their velocities and Gear history; the neighbour
        list is rebuilt (pairs of two non-free grains are not listed) and the accelerations of
        the free grains restarted from the current forces.
        """
        p = self.particles
        kind = np.asarray(kind, dtype=np.int8)
        if kind.shape != p.kind.shape:
            raise ValueError(f"kind has shape {kind.shape}, expected {p.kind.shape}")
        held = kind == K.FIXED
        for name in Particles.HISTORY[1:]:
            getattr(p, name)[held] = 0.0
        p.kind[:] = kind
        self.initialise_accelerations()

    def _contact_arguments(self) -> dict[str, Any]:
        """The keyword arguments every contact kernel takes (``_kernels`` layout): the grains'
        state, the neighbour list, the walls, the periods and the contact law. Built per call:
        ``load_state`` and ``set_virtual_mass`` replace some of these arrays."""
        p, nb, law = self.particles, self.neighbours, self.law
        return dict(
            pos=p.position, vel=p.velocity, omg=p.omega, radius=p.radius,
            mass=self.integration_mass, kind=p.kind, nb_i=nb.i, nb_j=nb.j, nb_mstar=nb.mstar,
            nb_hist=nb.hist, nb_state=nb.state, nb_count=nb.count, wall_y=self.wall_y,
            wall_dir=self.wall_dir, wall_vel=self.wall_vel, wall_hist=self.wall_hist,
            wall_state=self.wall_state, lx=self.period_x, lz=self.period_z,
            kn_per_mass=law.kn_per_mass, cn_per_mass=law.cn_per_mass, kt_ratio=law.kt_ratio,
            mu=law.friction,
        )

    def _forces(self, dt: float, ext_force: np.ndarray, ext_torque: np.ndarray) -> None:
        K.contact_forces(
            **self._contact_arguments(), inertia=self.integration_inertia, force=self.force,
            torque=self.torque, ext_force=ext_force, ext_torque=ext_torque, gravity=self.gravity,
            damping=self.damping, dt=dt,
        )

    def _set_external(self, force: np.ndarray | None, torque: np.ndarray | None) -> None:
        """Hold a new external load from now on, shifting the Gear history to match.

        The load is piecewise constant and jumps at the start of this step: adding the jump
        divided by mass (inertia) to the stored acceleration (angular acceleration) makes the
        history that of the new right-hand side, so the jump costs no Gear start-up error.
        """
        p = self.particles
        free = p.kind == K.FREE
        for new, held, history, inertia in (
            (force, self.external_force, p.acceleration, self.integration_mass),
            (torque, self.external_torque, p.omega_dot, self.integration_inertia),
        ):
            new = self._zero if new is None else np.asarray(new, dtype=np.float64)
            if new.shape != (p.n, 3):
                raise ValueError(f"external load has shape {new.shape}, expected ({p.n}, 3)")
            if np.array_equal(new, held):
                continue
            history[free] += (new[free] - held[free]) / inertia[free, None]
            held[:] = new

    def run_steps(self, nsteps: int, dt: float | None = None,
                  external_force: np.ndarray | None = None,
                  external_torque: np.ndarray | None = None) -> None:
        """``nsteps`` Gear steps of ``dt`` (default dt_dem) in one compiled call."""
        dt = self.dt_dem if dt is None else float(dt)
        if not 0.0 < dt <= self.dt_dem * (1.0 + 1e-12):
            raise ValueError(f"DEM step {dt!r} outside (0, dt_dem = {self.dt_dem!r}]")
        self._set_external(external_force, external_torque)
        p, nb = self.particles, self.neighbours
        external_force = self._kernel_external_force()
        predicted = False
        remaining = int(nsteps)
        while remaining > 0:
            done, status = K.advance(
                **self._contact_arguments(), acc=p.acceleration, jrk=p.jerk, omg1=p.omega_dot,
                omg2=p.omega_ddot, inertia=self.integration_inertia, force=self.force,
                torque=self.torque, ext_force=external_force, ext_torque=self.external_torque,
                gravity=self.gravity, ref_pos=nb.ref_pos, skin=nb.skin, damping=self.damping,
                dt=dt, nsteps=remaining, predicted=predicted, clock=self._clock,
                counters=self.counters,
            )
            remaining -= done
            predicted = status == K.STATUS_LIST_FULL
            if predicted:
                nb.grow()

    def step(self, dt: float | None = None, external_force: np.ndarray | None = None,
             external_torque: np.ndarray | None = None) -> None:
        """One Gear step of length dt <= dt_dem (default dt_dem)."""
        self.run_steps(1, dt, external_force, external_torque)

    def advance(self, duration: float, external_force: np.ndarray | None = None,
                external_torque: np.ndarray | None = None) -> int:
        """Advance by ``duration``: floor(duration/dt_dem) steps of dt_dem, then one remainder
        step (shorter than dt_dem) if one is left; the external load is held fixed.
        Returns the number of steps taken."""
        if duration <= 0.0:
            return 0
        n_full = math.floor(duration / self.dt_dem * (1.0 + 1e-12))
        remainder = duration - n_full * self.dt_dem
        if n_full > 0:
            self.run_steps(n_full, self.dt_dem, external_force, external_torque)
        if remainder > 1e-9 * self.dt_dem:
            self.run_steps(1, remainder, external_force, external_torque)
            return n_full + 1
        return n_full

    def advance_lubricated(self, duration: float, external_force: np.ndarray,
                           external_torque: np.ndarray, lubrication: Lubrication,
                           candidates: CandidatePairs) -> None:
        """Advance by ``duration`` in steps of dt_dem (the last one shorter) with the external
        load of each step = ``external_force`` + the lubrication force at the step's start
        (``lubrication`` over the pairs ``candidates`` lists), ``external_torque`` held."""
        p, nb = self.particles, self.neighbours
        drive = np.ascontiguousarray(external_force, dtype=np.float64)
        if drive.shape != (p.n, 3):
            raise ValueError(f"external load has shape {drive.shape}, expected ({p.n}, 3)")
        # the force part of the load is set step by step in the kernel: hold it as it is here
        self._set_external(self.external_force, external_torque)
        work = np.empty((2, p.n, 3))
        remaining, predicted = float(duration), False
        while True:
            pairs = candidates.pairs(p.position, p.radius)
            remaining, status = LK.advance_lubricated(
                **self._contact_arguments(), acc=p.acceleration, jrk=p.jerk, omg1=p.omega_dot,
                omg2=p.omega_ddot, inertia=self.integration_inertia, force=self.force,
                torque=self.torque, drive_force=drive, held_force=self.external_force,
                ext_force=work[0], ext_torque=self.external_torque, gravity=self.gravity,
                virtual_mass=self.virtual_mass, ref_pos=nb.ref_pos, skin=nb.skin,
                damping=self.damping, dt_dem=self.dt_dem, duration=remaining,
                predicted=predicted, clock=self._clock, counters=self.counters, pairs=pairs,
                listed_at=candidates.listed_at, half_skin=0.5 * candidates.skin,
                **lubrication.law_arguments(), **lubrication.wall_arguments(), lub=work[1],
            )
            if status == K.STATUS_OK:
                return
            predicted = status == K.STATUS_LIST_FULL
            if predicted:
                nb.grow()

    # ------------------------------------------------------------------ output
    def contact_moment(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(M (N,3,3), contact list) at the current state; see ``_kernels.contact_moments``.

        M_p = sum_q f^{pq} (x) r^{pc}, r^{pc} = (d_p/2 - delta/2) n^{pq}; the list holds
        ``pairs`` (M,2) (j = -1 - w for wall w), ``force`` (M,3) on the first grain and
        ``branch`` (M,3) = x_j - x_i (minimum image; for a wall, centre to contact point).
        """
        p, nb = self.particles, self.neighbours
        n = p.n
        cap = int(nb.count[0]) + n * max(1, len(self.walls))
        moment = np.zeros((n, 3, 3))
        pairs = np.zeros((cap, 2), dtype=np.int64)
        force = np.zeros((cap, 3))
        branch = np.zeros((cap, 3))
        m = K.contact_moments(
            **self._contact_arguments(), moment=moment, pairs=pairs, pair_force=force,
            pair_branch=branch,
        )
        return moment, {"pairs": pairs[:m], "force": force[:m], "branch": branch[:m]}

    def kinetic_energy(self) -> tuple[float, float]:
        """(translational, rotational) kinetic energy of the free grains."""
        p = self.particles
        free = p.kind == K.FREE
        kt = 0.5 * float(np.sum(p.mass[free] * np.sum(p.velocity[free] ** 2, axis=1)))
        kr = 0.5 * float(np.sum(p.inertia[free] * np.sum(p.omega[free] ** 2, axis=1)))
        return kt, kr

    def grain_flux(self) -> float:
        """q = Σ V_p u_px over the free grains per unit area of the periodic x–z plane (a
        non-periodic axis counts 1): the paper's Fig. 2 flux."""
        p = self.particles
        free = p.kind == K.FREE
        area = (self.period_x or 1.0) * (self.period_z or 1.0)
        return float(np.sum(p.volume()[free] * p.velocity[free, 0]) / area)

    def max_overlap(self) -> float:
        """Largest overlap over all listed pairs and walls, in units of the mean diameter."""
        _, contacts = self.contact_moment()
        if contacts["pairs"].shape[0] == 0:
            return 0.0
        p = self.particles
        i, j = contacts["pairs"][:, 0], contacts["pairs"][:, 1]
        dist = np.linalg.norm(contacts["branch"], axis=1)
        rj = np.where(j >= 0, p.radius[np.maximum(j, 0)], 0.0)
        overlap = np.where(j >= 0, p.radius[i] + rj - dist, 2.0 * (p.radius[i] - dist))
        return float(overlap.max() / p.diameter.mean())

    def contact_counts(self) -> dict[str, int]:
        """Open contacts by state after the last step (grain pairs and walls together)."""
        m = int(self.neighbours.count[0])
        states = np.concatenate([self.neighbours.state[:m], self.wall_state.ravel()])
        return {"sticking": int(np.sum(states == K.STICK)), "sliding": int(np.sum(states == K.SLIDE))}

    # ------------------------------------------------------------------ restart
    def state(self) -> dict[str, Any]:
        """Everything an exact restart needs (Gear history, list, every spring history)."""
        p = self.particles
        return {
            "time": self.time,
            "particles": {name: getattr(p, name).copy() for name in Particles.HISTORY},
            "kind": p.kind.copy(),
            "neighbours": self.neighbours.state_dict(),
            "wall_hist": self.wall_hist.copy(),
            "wall_state": self.wall_state.copy(),
            "external_force": self.external_force.copy(),
            "external_torque": self.external_torque.copy(),
            "counters": self.counters.copy(),
            "damping": self.damping,
        }

    def load_state(self, state: dict[str, Any]) -> None:
        p = self.particles
        for name in Particles.HISTORY:
            getattr(p, name)[:] = state["particles"][name]
        p.kind[:] = state["kind"]
        self.neighbours.load_state_dict(state["neighbours"], self.integration_mass, p.kind)
        self.wall_hist[:] = state["wall_hist"]
        self.wall_state[:] = state["wall_state"]
        self.external_force[:] = state["external_force"]
        self.external_torque[:] = state["external_torque"]
        self.counters[:] = state["counters"]
        self.damping = float(state.get("damping", 0.0))  # absent from older checkpoints
        self.time = float(state["time"])
