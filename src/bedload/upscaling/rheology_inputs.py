"""The inputs of the rheology (Sec. III D, IV B): shear rates, pressures, numbers, viscosities.

  γ̇ = ∂⟨u_x⟩/∂y with ⟨u⟩ = φ⟨u_p⟩^p + ε⟨u⟩^f (as the paper does in eqs. 50 and 54, not ⟨u⟩^m)
  γ̇^p = ∂⟨u_px⟩^p/∂y
  P^p = −Σ^p_yy (the paper's choice) and P^p_trace = −tr(Σ^p)/3
  I = |γ̇^p| d / √(P^p/ρ_p)  (34),  J = |γ̇^p| η_f / P^p  (35),  K = J + α I²  (36), α = 0.635
  Re_i^p = ρ_f |γ̇^p| d² / η_f
  η_eq^f = ½(Σ^f_xy + Σ^f_yx) / γ̇  (50)          μ_eq^p = ½(Σ^p_xy + Σ^p_yx) / (−Σ^p_yy)  (53)
  η_eq^m = ½(Σ^p_xy + Σ^p_yx + Σ^f_xy + Σ^f_yx) / γ̇  (54)
  μ_eq^m = η_eq^f γ̇ / P^p + μ_eq^p  (Sec. IV B 4)     F = P^p / (η_f γ̇)
  drag_rz = 18 η_f φ (⟨u_x⟩^f − ⟨u_px⟩^p) / (d² (1 − φ)^2.65)  (Richardson–Zaki, eq. C2)

with d the mean diameter of the run. The static zone y < h_bed − 4d (Sec. IV B) is flagged in
``static``; the rheology excludes it.
"""

from __future__ import annotations

import numpy as np

ALPHA_K = 0.635  # Trulsson et al. (2012), eq. (36)
STATIC_DEPTH = 4.0  # in mean diameters below h_bed (Sec. IV B)


def _safe_div(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return np.where(b != 0, a / np.where(b != 0, b, 1.0), np.nan)


def rheology_inputs(
    y: np.ndarray,
    phi: np.ndarray,
    u_vol: np.ndarray,
    u_f: np.ndarray,
    u_p: np.ndarray,
    sigma_f: np.ndarray,
    sigma_p: np.ndarray,
    d: float,
    rho_f: float,
    rho_p: float,
    eta_f: float,
) -> dict[str, np.ndarray]:
    """The rheology inputs as (..., ny) profiles keyed by their profiles-file names."""
    gamma_dot = np.gradient(u_vol, y, axis=-1, edge_order=2)
    gamma_dot_p = np.gradient(u_p, y, axis=-1, edge_order=2)
    p_p = -sigma_p[..., 1, 1]
    p_trace = -np.trace(sigma_p, axis1=-2, axis2=-1) / 3.0
    shear_f = 0.5 * (sigma_f[..., 0, 1] + sigma_f[..., 1, 0])
    shear_p = 0.5 * (sigma_p[..., 0, 1] + sigma_p[..., 1, 0])
    abs_gp = np.abs(gamma_dot_p)
    with np.errstate(invalid="ignore", divide="ignore"):
        inertial = abs_gp * d / np.sqrt(np.where(p_p > 0, p_p, np.nan) / rho_p)
    viscous = _safe_div(abs_gp * eta_f, np.where(p_p > 0, p_p, np.nan))
    eta_f_eq = _safe_div(shear_f, gamma_dot)
    mu_p = _safe_div(shear_p, p_p)
    return {
        "gamma_dot": gamma_dot,
        "gamma_dot_p": gamma_dot_p,
        "P_p": p_p,
        "P_p_trace": p_trace,
        "I": inertial,
        "J": viscous,
        "K": viscous + ALPHA_K * inertial**2,
        "Re_i_p": rho_f * abs_gp * d * d / eta_f,
        "eta_eq_f": eta_f_eq,
        "mu_eq_p": mu_p,
        "eta_eq_m": _safe_div(shear_f + shear_p, gamma_dot),
        "mu_eq_m": _safe_div(shear_f, p_p) + mu_p,
        "F": _safe_div(p_p, eta_f * gamma_dot),
        "drag_rz": 18.0 * eta_f * phi * (u_f - np.nan_to_num(u_p)) / (d * d * (1.0 - phi) ** 2.65),
    }


def static_mask(y: np.ndarray, h_bed: float, d: float) -> np.ndarray:
    """True in the static zone y < h_bed − 4d, excluded from the rheology (Sec. IV B)."""
    return y < h_bed - STATIC_DEPTH * d
