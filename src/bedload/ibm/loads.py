"""Hydrodynamic force, torque and fluid stresslet of each particle (eqs. 6–7; docs/ibm.md).

Gravity is NOT in the fluid equations: the fluid solves for the dynamic pressure p = P − P_h,
P_h = ρ_f g·(x − x_ref) the hydrostatic pressure, and the buoyancy −ρ_f V_p g is added
explicitly (the DEM uses the reduced gravity (ρ_p − ρ_f) V_p g, which is eq. 4 with eq. 6's
hydrostatic part). The loads of the dynamic stress, with the IBM force density f summed over
the substep's forcing subloops and the change of the fluid velocity inside the particle over the
substep (Kempe & Fröhlich 2012; markers held at the substep's particle positions):

    F_h = ρ_f [ d/dt ∫α_p u dv − ∫ f dv + V_p ω × u_p ]                             (6)
    T_h = ρ_f [ d/dt ∫α_p r × u dv − ∫ r × f dv ]                                   (7)
    s_p = ρ_f [ d/dt ∫α_p u ⊗ r dv + I_V (ω⊗ω − |ω|² I) − ∫ f ⊗ r dv ] + ∫α_p σ dv − P_h(x_p) V_p I

With markers fixed over the substep, d/dt ∫ u is ∫ ∂u/∂t; the terms V_p ω × u_p and
I_V (ω⊗ω − |ω|² I) (I_V = ∫ x² dv = V_p R²/5 over a sphere; the centripetal part of Du/Dt)
turn it into ∫ Du/Dt for the rigid motion inside the particle. The stresslet's volume form is
derived in docs/ibm.md: s_p = ∫_S (σ·n) ⊗ r dS = ∫_V [ρ_f (Du/Dt − f − g) ⊗ r + σ] dv, whose
g term vanishes about the centre; its hydrostatic part is −P_h(x_p) V_p I.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bedload.ibm.boundary import FieldMoments, ForcingSums


@dataclass
class HydroLoads:
    """Per-particle hydrodynamic force (P, 3), torque (P, 3) and fluid stresslet (P, 3, 3)."""

    force: np.ndarray
    torque: np.ndarray
    stresslet: np.ndarray

    @classmethod
    def zeros(cls, count: int) -> HydroLoads:
        return cls(np.zeros((count, 3)), np.zeros((count, 3)), np.zeros((count, 3, 3)))


def sphere_volume(radii: np.ndarray) -> np.ndarray:
    return 4.0 / 3.0 * np.pi * radii ** 3


def hydrodynamic_loads(
    rho_f: float,
    radii: np.ndarray,
    velocity: np.ndarray,
    omega: np.ndarray,
    forcing: ForcingSums,
    rate: FieldMoments,
    stress: np.ndarray | None = None,
    hydrostatic_pressure: np.ndarray | None = None,
) -> HydroLoads:
    """Assemble eqs. (6)–(7) and the stresslet from the substep's integrals.

    ``forcing``: ∫f, ∫r×f, ∫f⊗r summed over the forcing subloops; ``rate``: the α_p-weighted
    moments of (u^k − u^{k−1}) / Δt_k; ``stress``: ∫α_p σ dv (dynamic), or None to leave it out;
    ``hydrostatic_pressure``: P_h at each centre (None: no gravity).
    """
    volume = sphere_volume(radii)
    force = rho_f * (rate.integral - forcing.force + volume[:, None] * np.cross(omega, velocity))
    torque = rho_f * (rate.angular - forcing.torque)
    inertia = (volume * radii ** 2 / 5.0)[:, None, None]
    centripetal = np.einsum("pi,pj->pij", omega, omega) - np.einsum(
        "p,ij->pij", np.einsum("pi,pi->p", omega, omega), np.eye(3)
    )
    stresslet = rho_f * (rate.moment + inertia * centripetal - forcing.moment)
    if stress is not None:
        stresslet = stresslet + stress
    if hydrostatic_pressure is not None:
        stresslet = stresslet - (hydrostatic_pressure * volume)[:, None, None] * np.eye(3)
    return HydroLoads(force, torque, stresslet)
