"""Mesoscale stresses and the fluid–particle force (eqs. 20–24), from the kernel sums.

Σ^f = ε⟨σ⟩^f + n⟨s^f⟩^p − ρ_f ε⟨u' ⊗ u'⟩^f                  (eq. 21)
      ε⟨σ⟩^f = −ε⟨p⟩^f I + ε⟨τ⟩^f  (pressure and viscous parts kept apart)
      n⟨s^f⟩^p = Σ_p G(y, y_p) ∫_S (σ·n) ⊗ r dS     (eq. 23 as corrected in docs/ibm.md:
                 no d/2 factor, r = (d_p/2) n with each grain's own diameter)
Σ^p = n⟨s^s⟩^p − ρ_p φ⟨u'_p ⊗ u'_p⟩^p                       (eq. 22)
      n⟨s^s⟩^p = Σ_p G(y, y_p) Σ_q f_c^{pq} ⊗ r^{pq}           (eq. 24, lever from the run file)
n⟨f_h⟩^p = Σ_p G(y, y_p) f_h^p                               (eq. 20)

Index order [i, j] = [force component, lever/normal component], so (∇·Σ)_i = ∂Σ_iy/∂y.
All functions accept arrays with any leading (sample) axes before the height axis.
"""

from __future__ import annotations

import numpy as np

#: tensor components written to the profiles file
COMPONENTS = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "yx": (1, 0)}


def fluid_stress_parts(sums: dict[str, np.ndarray], rho_f: float) -> dict[str, np.ndarray]:
    """The parts of Σ^f (eq. 21) as (..., ny, 3, 3) tensors, and their sum ``total``."""
    eye = np.eye(3)
    parts = {
        "pressure": -sums["eps_p"][..., None, None] * eye,
        "viscous": sums["eps_tau"],
        "stresslet": sums["n_sf"],
        "reynolds": -rho_f * sums["eps_upup"],
    }
    parts["total"] = parts["pressure"] + parts["viscous"] + parts["stresslet"] + parts["reynolds"]
    return parts


def particle_stress_parts(
    sums: dict[str, np.ndarray], rho_p: float, floor: float
) -> dict[str, np.ndarray]:
    """The contact and kinetic parts of Σ^p (eqs. 22, 24) and their sum ``total``, plus
    ``contact_line``, the contact part spread along the branches (``averages.contact_line_sum``).

    The kinetic part uses ⟨u'_p ⊗ u'_p⟩^p = n⟨u'_p ⊗ u'_p⟩^p / n; where there are no grains
    (n <= floor) it is zero, as φ is.
    """
    n = sums["n"]
    good = (n > floor)[..., None, None]
    fluct = np.where(good, sums["n_upup"] / np.where(good, n[..., None, None], 1.0), 0.0)
    parts = {
        "contact": sums["n_sc"],
        "kinetic": np.where(good, -rho_p * sums["phi"][..., None, None] * fluct, 0.0),
        "contact_line": sums["n_sc_line"],
    }
    parts["total"] = parts["contact"] + parts["kinetic"]
    return parts


def divergence_y(tensor: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(∇·Σ)_i = ∂Σ_iy/∂y for a (..., ny, 3, 3) tensor profile: (..., ny, 3)."""
    return np.gradient(tensor[..., :, 1], y, axis=-2, edge_order=2)


def hydrodynamic_forces(
    sums: dict[str, np.ndarray], sigma_f: np.ndarray, y: np.ndarray
) -> dict[str, np.ndarray]:
    """n⟨f_h⟩^p (eq. 20), the generalized buoyancy φ∇·Σ^f and n⟨f_1⟩^p = n⟨f_h⟩^p − φ∇·Σ^f."""
    buoyancy = sums["phi"][..., None] * divergence_y(sigma_f, y)
    return {"n_fh": sums["n_fh"], "buoyancy": buoyancy, "n_f1": sums["n_fh"] - buoyancy}
