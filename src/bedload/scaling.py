"""The one module of derived numbers: (r, Re_p, θ) ↔ (ρ_f, η_f, g, Γ̇, d), DEM time scales.

Bedload scenes work in units of the mean grain diameter ``d``, the far-field shear rate ``Γ̇``
(time unit ``1/Γ̇``) and the fluid density ``ρ_f`` (paper Sec. II and Table I):

- density ratio         r     = ρ_p / ρ_f
- particle Reynolds     Re_p  = ρ_f Γ̇ d² / η_f                 → η_f = 1/Re_p
- Shields number        θ     = η_f Γ̇ / ((ρ_p − ρ_f) g d)       → g = 1/((r − 1) θ Re_p)
- Galileo number        Ga    = sqrt(g d³ ρ_f Δρ) / η_f = sqrt(Re_p/θ)
- Stokes number         St    = ρ_p Γ̇ d² / η_f = r Re_p
- Stokes velocity       V_s   = (ρ_p − ρ_f) g d² / (18 η_f)      → V_s/(Γ̇ d) = 1/(18 θ)

The top wall moves at ``Γ̇ h_f`` where ``h_f`` is the clear-fluid thickness above the bed, L_y/2
in the paper ("The speed at the top of the domain is imposed as Γ̇ L_y/2 (where L_y/2 is the
fluid thickness)", Sec. II C), and the bulk Reynolds number is Re_B = ρ_f Γ̇ h_f²/(2 η_f)
(= ρ_f Γ̇ L_y²/(8 η_f) = 50 Re_p there).

DEM (Sec. II B): collision time t_col = c sqrt(d/g) with c <= 10⁻³, time step
Δt_DEM = t_col/50, and a linear spring–dashpot whose stiffness and damping give that contact
duration and the dry restitution coefficient e for a pair of effective mass m_eff.

All functions are plain arithmetic on floats (any consistent unit system works); the bedload
scene calls them in the d, 1/Γ̇, ρ_f units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Dimensionless:
    """The paper's control parameters: density ratio r, Re_p and Shields number θ."""

    density_ratio: float
    reynolds: float
    shields: float

    @property
    def galileo(self) -> float:
        """Ga = sqrt(Re_p/θ) (Table I caption)."""
        return math.sqrt(self.reynolds / self.shields)

    @property
    def stokes(self) -> float:
        """St = r Re_p (Table I caption)."""
        return self.density_ratio * self.reynolds

    @property
    def viscosity(self) -> float:
        """η_f in units ρ_f Γ̇ d² (= 1/Re_p)."""
        return 1.0 / self.reynolds

    @property
    def gravity(self) -> float:
        """|g| in units Γ̇² d (= 1/((r − 1) θ Re_p))."""
        return 1.0 / ((self.density_ratio - 1.0) * self.shields * self.reynolds)

    @property
    def settling_velocity(self) -> float:
        """Stokes velocity V_s in units Γ̇ d (= 1/(18 θ), Fig. 2 caption)."""
        return stokes_velocity(self.density_ratio, self.gravity, 1.0, self.viscosity)


def dimensionless_from_dimensional(
    rho_f: float, eta_f: float, g: float, d: float, rho_p: float, shear_rate: float
) -> Dimensionless:
    """(r, Re_p, θ) of a dimensional set-up (any consistent units, e.g. SI)."""
    return Dimensionless(
        density_ratio=rho_p / rho_f,
        reynolds=rho_f * shear_rate * d**2 / eta_f,
        shields=eta_f * shear_rate / ((rho_p - rho_f) * g * d),
    )


def stokes_velocity(density_ratio: float, g: float, d: float, eta_f: float, rho_f: float = 1.0) -> float:
    """V_s = (ρ_p − ρ_f) g d² / (18 η_f)."""
    return (density_ratio - 1.0) * rho_f * g * d**2 / (18.0 * eta_f)


def top_wall_speed(shear_rate: float, fluid_thickness: float) -> float:
    """Speed of the top wall that imposes the shear rate Γ̇ over the clear fluid: Γ̇ h_f."""
    return shear_rate * fluid_thickness


def shear_rate_from_wall_speed(wall_speed: float, fluid_thickness: float) -> float:
    """Γ̇ = U_top / h_f (inverse of ``top_wall_speed``)."""
    return wall_speed / fluid_thickness


def bulk_reynolds(reynolds: float, fluid_thickness: float, d: float = 1.0) -> float:
    """Re_B = ρ_f Γ̇ h_f² / (2 η_f) = Re_p (h_f/d)²/2 (Sec. II C, with h_f = L_y/2)."""
    return reynolds * (fluid_thickness / d) ** 2 / 2.0


def viscous_time(thickness: float, eta_f: float, rho_f: float = 1.0) -> float:
    """Diffusion time h²/ν of a fluid layer; the fixed-bed Couette phase needs about this long."""
    return rho_f * thickness**2 / eta_f


def collision_time(g: float, d: float = 1.0, factor: float = 1e-3) -> float:
    """t_col = factor · sqrt(d/g); the paper requires factor <= 10⁻³ (Sec. II B)."""
    return factor * math.sqrt(d / g)


def dem_time_step(t_col: float, steps_per_collision: int = 50) -> float:
    """Δt_DEM = t_col / 50 (Sec. II B)."""
    return t_col / steps_per_collision


def grain_mass(d: float, rho_p: float) -> float:
    """Mass ρ_p π d³/6 of a sphere of diameter d."""
    return rho_p * math.pi * d**3 / 6.0


def contact_parameters(restitution: float, t_col: float, effective_mass: float) -> tuple[float, float]:
    """Normal stiffness k_n and damping coefficient γ_n of a linear spring–dashpot contact.

    For m_eff ẍ + γ_n ẋ + k_n x = 0 the contact lasts t_col = π/ω with
    ω² = k_n/m_eff − (γ_n/2m_eff)², and the rebound speed ratio is e = exp(−γ_n t_col/(2 m_eff)),
    so k_n = m_eff (π² + ln² e)/t_col² and γ_n = −2 m_eff ln(e)/t_col.
    """
    log_e = math.log(restitution)
    k_n = effective_mass * (math.pi**2 + log_e**2) / t_col**2
    gamma_n = -2.0 * effective_mass * log_e / t_col
    return k_n, gamma_n


def mean_cube_uniform(dispersion: float) -> float:
    """⟨(d_p/d)³⟩ for d_p/d uniform on [1 − δ, 1 + δ]: 1 + δ²."""
    return 1.0 + dispersion**2
