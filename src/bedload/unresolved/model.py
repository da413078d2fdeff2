"""``UnresolvedModel``: the DEM grains in the 1-D fluid column, coupled by a drag law.

Rung 1 of the fidelity ladder (docs/unresolved.md): the grains are the resolved scene's DEM
(eqs. 4–5, contacts, Gear), the fluid the x–z-averaged column of ``bedload.unresolved.column``.
One step of Δt (``time_step``):

1. the grains are projected on the cells (``Projection``): φ(y) and each grain's share W of
   the cells; the local φ_p = Σ_j W_jp φ_j sets its drag coefficient
   c_p = 3π η_f d_p (1 − φ_p)^−(l−2) (eq. C2 per grain, ``DragLaw``), and φ on the faces the
   fluid phase's viscosity η = η_f (1 − φ)^−β (eq. 32; β = 0: the clear fluid);
2. the column advances with the drag's sink the reaction of the grains' forces,
   Σ_p W_jp c_p (ū_p − u_p)/(A Δy), ū_p = Σ_k W_kp u_k the fluid velocity at the grain:
   implicit in the cell's own velocity through β_j = Σ_p W_jp c_p/(A Δy), the difference
   Σ_p W_jp c_p ū_p/(A Δy) − β_j u_j (which sums to zero over the cells) taken at the start of
   the step, as are the grains' velocities; so the sink equals the reaction exactly once the
   flow is steady. A sink from each cell's own velocity alone, Σ_p W_jp c_p (u_j − u_p), would
   move momentum across every grain's weights, from where the fluid is fast to where it is
   slow: a spurious viscosity of order n c σ_W² (σ_W² the variance of a grain's weights), many
   times η_f in the bed at h_g = d (decision 98). At frozen grain velocities the fluid step is
   unconditionally stable: with D = W C Wᵀ/(A Δy), positive semi-definite with rows summing to
   β, the lagged operator diag(β) − D is a graph Laplacian, bounded by the implicit diag(β);
   the coupled step is bounded by ``relaxation_fraction`` as before;
3. each grain gets f_p = c_p (u_f(y_p) − u_p), u_f(y_p) = Σ_j W_jp u_j the new fluid velocity
   at the grain (the vertical fluid velocity is zero), held over the DEM steps of Δt with the
   reduced gravity (1 − ρ_f/ρ_p) g: buoyancy is the hydrostatic one.

The fluid loses exactly Σ_p f_p Δt in x and z (sink minus reaction is (diag β − D)(u' − u),
whose column sums vanish), so the x and z momentum of fluid plus grains changes only by the
wall stresses (``tests/unresolved/test_bedload_unresolved.py``). Outputs read the stress
η ∂u/∂y with η at the grains' positions at output time.
No hydrodynamic torque acts on the grains (docs/unresolved.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bedload.coupling import CouplingParameters, grain_and_plane_layout
from bedload.dem.particles import FREE
from bedload.dem.system import DemSystem
from bedload.unresolved.column import FluidColumn
from bedload.unresolved.drag import DragLaw
from bedload.unresolved.projection import Projection


class UnresolvedModel:
    """Fluid column + DEM advanced in one loop (implements ``bedload.simulation.Model``).

    ``dem`` must integrate the reduced gravity (``bedload.coupling.reduced_gravity``);
    ``gravity`` (the true g) gives the hydrostatic pressure P_h = ρ_f g·(x − x_ref), zero at
    ``hydrostatic_reference`` (on the lid), for the outputs. The fluid step is bounded by
    ``relaxation_fraction`` times the shortest drag relaxation time m_p/c_p of a free grain
    (the drag is held explicit over the grain's DEM steps) and by a free grain moving at most
    ``cfl`` cells (``stable_dt``). ``fluid_beta`` is β of the fluid phase's viscosity
    η_f (1 − φ)^−β (eq. 32), 0 for the clear fluid's.
    """

    MAX_OVERLAP = CouplingParameters.max_overlap
    """Largest grain overlap (mean diameters) before the run is stopped: the resolved one's."""

    SERIES = ("q", "kinetic_energy", "particle_kinetic_energy", "particle_rotational_energy",
              "dt", "max_overlap", "max_phi")

    def __init__(self, fluid: FluidColumn, dem: DemSystem, drag: DragLaw, area: float,
                 kernel_width: float, cfl: float = 0.5, relaxation_fraction: float = 0.1,
                 gravity: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 hydrostatic_reference: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 fluid_beta: float = 0.0):
        self.fluid, self.dem, self.drag = fluid, dem, drag
        self.fluid_beta = float(fluid_beta)
        self.projection = Projection(fluid.cells, fluid.dy, area, dem.particles.radius,
                                     kernel_width)
        self.cfl, self.relaxation_fraction = float(cfl), float(relaxation_fraction)
        self.gravity = np.asarray(gravity, dtype=np.float64)
        self.hydrostatic_reference = np.asarray(hydrostatic_reference, dtype=np.float64)
        self.force = np.zeros((dem.particles.n, 3))
        """Drag on every grain over the last step (fixed grains included)."""
        self.grains_held = False
        """True while every grain is held fixed (the fixed-bed phase of the initialisation):
        the DEM then only advances its clock."""
        self.last_dt = math.nan
        self._placed: tuple[np.ndarray, np.ndarray] | None = None  # ``coupling`` until grains move
        self.time = fluid.time
        self.iteration = fluid.iteration

    # ------------------------------------------------------------------ the time loop
    def coupling(self) -> tuple[np.ndarray, np.ndarray]:
        """(φ on the cells, drag coefficient c_p of every grain) at the grains' positions now,
        the projection placed there and the column's face viscosity set from φ (eq. 32); kept
        until a step or ``load_state`` moves the grains."""
        if self._placed is None:
            p = self.dem.particles
            self.projection.update(p.position[:, 1])
            phi = self.projection.solid_fraction()
            phi_p = self.projection.gather(phi[:, None])[:, 0]
            self._placed = phi, self.drag.coefficients(p.diameter, phi_p)
            if self.fluid_beta != 0.0:
                faces = np.concatenate([phi[:1], 0.5 * (phi[1:] + phi[:-1]), phi[-1:]])
                self.fluid.face_viscosity[:] = self.fluid.viscosity * (1.0 - faces) ** -self.fluid_beta
        return self._placed

    def time_step(self, dt: float) -> None:
        p = self.dem.particles
        phi, c = self.coupling()
        velocity = p.velocity.copy()
        at_grains = self.projection.gather(self.fluid.velocity.T)
        sums = self.projection.spread(np.column_stack([c, c[:, None] * (velocity - at_grains)]))
        drag = sums[:, 0]
        self.fluid.step(dt, 1.0 - phi, drag, sums[:, 1:] + drag[:, None] * self.fluid.velocity.T)
        self.force = c[:, None] * (self.projection.gather(self.fluid.velocity.T) - velocity)
        if self.grains_held:
            self.dem.time = self.dem.time + dt
        else:
            self.dem.advance(dt, self.force)
            self._placed = None
        self.last_dt = dt
        self.time, self.iteration = self.fluid.time, self.fluid.iteration

    def stable_dt(self) -> float:
        """min(the column's dt_max, ``relaxation_fraction`` × min over free grains of m_p/c_p,
        ``cfl`` Δy / the fastest free grain's speed)."""
        p = self.dem.particles
        free = p.kind == FREE
        limit = self.fluid.stable_dt()
        if not free.any():
            return limit
        _, c = self.coupling()
        relaxation = float(np.min(self.dem.integration_mass[free] / c[free]))
        limit = min(limit, self.relaxation_fraction * relaxation)
        speed = float(np.max(np.linalg.norm(p.velocity[free], axis=1)))
        return min(limit, self.cfl * self.fluid.dy / speed) if speed > 0.0 else limit

    # ------------------------------------------------------------------ Model protocol
    def health(self) -> str | None:
        if not np.all(np.isfinite(self.fluid.velocity)):
            return "fluid velocity is not finite (NaN/inf)"
        p = self.dem.particles
        if not (np.all(np.isfinite(p.position)) and np.all(np.isfinite(p.velocity))):
            return "particle state is not finite (NaN/inf)"
        height = self.fluid.height
        if np.any(p.position[:, 1] - p.radius > height):
            return f"a grain left the fluid column (above the lid at y = {height:g})"
        phi, _ = self.coupling()
        if phi.max() >= 1.0:
            return f"solid fraction {phi.max():.3g} >= 1 in a cell: the grains overlap too much"
        overlap = self.dem.max_overlap()
        if overlap > self.MAX_OVERLAP:
            return (f"grain overlap {overlap:.3g} d exceeds {self.MAX_OVERLAP:g} d: contacts "
                    "too soft for the impact velocities (reduce t_col)")
        return None

    def state(self) -> dict[str, Any]:
        return {"fluid": self.fluid.state(), "dem": self.dem.state(), "force": self.force.copy(),
                "last_dt": self.last_dt}

    def load_state(self, state: dict[str, Any]) -> None:
        self.fluid.load_state(state["fluid"])
        self.dem.load_state(state["dem"])
        self.force[...] = np.asarray(state["force"], dtype=np.float64)
        self.last_dt = float(state["last_dt"])
        self._placed = None
        self.time, self.iteration = self.fluid.time, self.fluid.iteration

    def diagnostics(self) -> dict[str, float]:
        """q (``DemSystem.grain_flux``), fluid and grain kinetic energies, Δt, overlap, max φ."""
        phi, _ = self.coupling()
        fluid = self.fluid
        cell = self.projection.area * fluid.dy
        kinetic = 0.5 * fluid.density * cell * float(np.sum((1.0 - phi) * fluid.velocity**2))
        kt, kr = self.dem.kinetic_energy()
        return {"q": self.dem.grain_flux(), "kinetic_energy": kinetic,
                "particle_kinetic_energy": kt, "particle_rotational_energy": kr,
                "dt": self.last_dt, "max_overlap": self.dem.max_overlap(),
                "max_phi": float(phi.max())}

    def progress_fields(self) -> dict[str, float]:
        """What a progress line shows: largest overlap (d), grain flux q, largest φ."""
        return {"overlap": self.dem.max_overlap(), "q": self.dem.grain_flux(),
                "φ_max": float(self.coupling()[0].max())}

    # ------------------------------------------------------------------ run files
    def snapshot_layout(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """(per-snapshot datasets, ragged contact columns): the resolved model's layout
        (``bedload.coupling.grain_and_plane_layout``, docs/hdf5.md)."""
        return grain_and_plane_layout(self.dem.particles.n, self.fluid.cells)

    def static(self) -> dict[str, np.ndarray]:
        p = self.dem.particles
        return {"particles/diameter": p.diameter.copy(), "particles/mobile": p.mobile,
                "planes/y": self.fluid.y}

    def hydrostatic_pressure(self, y: np.ndarray) -> np.ndarray:
        """P_h = ρ_f g·(x − x_ref) at heights ``y``."""
        return self.fluid.density * (y - self.hydrostatic_reference[1]) * self.gravity[1]

    def snapshot(self) -> dict[str, np.ndarray]:
        """Grains (state, drag as ``force_hydro`` without the buoyancy, no torque, stresslet,
        contact moment), contacts and the column's plane means. ε in the planes is each cell's
        exact fluid share (the grains' volumes unsmoothed, as the resolved planes are of the
        sharp indicator), which ``bedload upscale`` smooths with its own h_g. The column's
        stress is σ = −P_h I + τ, τ_xy = τ_yx = η ∂u/∂y (and z alike): the planes hold ε u,
        ε u⊗u, ε P_h and ε τ, each grain's stresslet V_p σ(y_p), what a sphere's surface
        integral ∫ σ·n ⊗ r dS gives in a uniform σ; the upscaled Σ^f = ε⟨σ⟩^f + n⟨s^f⟩^p
        (eq. 45) is then the column's σ (docs/unresolved.md)."""
        p, fluid = self.dem.particles, self.fluid
        moment, contacts = self.dem.contact_moment()
        self.coupling()  # places the projection at the grains
        eps = 1.0 - self.projection.solid_fraction(smooth=False)
        u, tau = fluid.velocity.T, fluid.cell_stress().T
        grain_stress = _stress_tensor(self.hydrostatic_pressure(p.position[:, 1]),
                                      self.projection.gather(tau))
        viscous = _stress_tensor(np.zeros(fluid.cells), tau)
        return {
            "particles/position": p.position.copy(), "particles/velocity": p.velocity.copy(),
            "particles/omega": p.omega.copy(), "particles/force_hydro": self.force.copy(),
            "particles/torque_hydro": np.zeros((p.n, 3)),
            "particles/stresslet": p.volume()[:, None, None] * grain_stress,
            "particles/contact_moment": moment,
            "contacts/pairs": contacts["pairs"], "contacts/force": contacts["force"],
            "contacts/branch": contacts["branch"],
            "planes/eps": eps, "planes/eps_u": eps[:, None] * u,
            "planes/eps_uu": eps[:, None, None] * u[:, :, None] * u[:, None, :],
            "planes/eps_p": eps * self.hydrostatic_pressure(fluid.y),
            "planes/eps_tau": eps[:, None, None] * viscous,
        }


def _stress_tensor(pressure: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """−P I + τ ⊗ e_y + e_y ⊗ τ (m, 3, 3) from P (m) and τ (m, 3), τ_y = 0: the column's σ."""
    out = -pressure[:, None, None] * np.eye(3)
    out[:, :, 1] += tau
    out[:, 1, :] += tau
    return out
