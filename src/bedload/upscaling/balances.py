"""Every term of the mesoscale momentum balances, eqs. (42)–(49), and their errors.

With the typos of the paper fixed (docs/upscale.md: eq. 46 reads ρ_p φ g_y; eqs. 47 and 49 read
ρ_p φ; eq. 48 has φ on its left-hand side), for phase a ∈ {f, p} and direction i ∈ {x, y}:

  fluid   (42, 44):  ρ_f ε⟨u_y⟩^f ∂⟨u_i⟩^f/∂y = ε ∂Σ^f_iy/∂y − n⟨f_1⟩^p_i + ρ_f ε g_i
  grains  (46, 48):  ρ_p φ⟨u_py⟩^p ∂⟨u_pi⟩^p/∂y = ∂Σ^p_iy/∂y + φ ∂Σ^f_iy/∂y + n⟨f_1⟩^p_i + ρ_p φ g_i

(g_x = 0 in the paper; it is kept so that a tilted gravity is balanced too). Term names in the
profiles file: ``bal_<a>_<i>_<term>`` with term ∈ {inertia, stress, buoyancy (grains only), f1,
weight}; the balance error ζ_b = right-hand side − left-hand side is ``zeta_b_<a>_<i>``.

The integral cumulative error ζ_ic compares Σ_iy computed from the micro data with the stress
obtained by integrating the balance, written as eqs. (18)–(19),

  ∂Σ^f_iy/∂y = ρ_f ε ⟨u_y⟩^f ∂⟨u_i⟩^f/∂y + n⟨f_h⟩^p_i − ρ_f ε g_i,
  ∂Σ^p_iy/∂y = ρ_p φ ⟨u_py⟩^p ∂⟨u_pi⟩^p/∂y − n⟨f_h⟩^p_i − ρ_p φ g_i,

downwards from the highest height outside the near-wall region, where it takes the computed
value: ``Sigma_<a>_<i>y_int`` and ``zeta_ic_<a>_<i>`` = integrated − computed (stress units).
A check of the data beyond the paper's eq. (24), where the run file has contact lists: with
each contact's stress spread along its branch (Σ^p_line) and the grains' mass at their centres
(ρ_p n⟨V_p⟩ g_i, ``bal_p_<i>_weight_centres``), the granular balance is exact off the walls
for a translation-invariant kernel (Goldhirsch 2010); its residual is ``zeta_b_p_<i>_line``.
What the paper's ζ_b^p shows beyond it is the centre-point (eqs. 15, 24) error.

The near-wall region (within 3 h_g of the top wall or of the top of the fixed grains of the
rough bottom wall) is flagged in ``near_wall``; the balances are not expected to close there.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import cumulative_trapezoid

DIRECTIONS = {"x": 0, "y": 1}
NEAR_WALL_WIDTH = 3.0  # in h_g


def near_wall_mask(y: np.ndarray, hg: float, ly: float, floor: float = 0.0) -> np.ndarray:
    """True within 3 h_g of the top wall or of ``floor``, the top of the rough bottom wall's
    fixed grains: there the kernel is truncated (the bias of a filtered linear profile decays
    as exp(−(distance/h_g)²): 2 % of its slope at 2 h_g, 1e-4 at 3 h_g), and the fixed grains
    count in φ but carry no stress or force in the particle sums, so the balances are not
    expected to close."""
    return (y < floor + NEAR_WALL_WIDTH * hg) | (y > ly - NEAR_WALL_WIDTH * hg)


def _integrate_down(y: np.ndarray, slope: np.ndarray, value: np.ndarray, ref: int) -> np.ndarray:
    """S(y) = S_computed(y_ref) + ∫_{y_ref}^{y} slope dy' along the last axis."""
    cum = cumulative_trapezoid(slope, y, axis=-1, initial=0.0)
    return value[..., ref : ref + 1] + cum - cum[..., ref : ref + 1]


def momentum_balances(
    y: np.ndarray,
    phi: np.ndarray,
    sigma_f: np.ndarray,
    sigma_p: np.ndarray,
    forces: dict[str, np.ndarray],
    f_conv: np.ndarray,
    p_conv: np.ndarray,
    rho_f: float,
    rho_p: float,
    g: np.ndarray,
    near_wall: np.ndarray,
    sigma_p_line: np.ndarray,
    n_vol: np.ndarray,
) -> dict[str, np.ndarray]:
    """All terms of eqs. (42)–(49), ζ_b and ζ_ic, as (..., ny) profiles keyed by their names.

    sigma_f, sigma_p: (..., ny, 3, 3); forces: ``n_fh``, ``buoyancy``, ``n_f1`` (..., ny, 3);
    f_conv, p_conv: ⟨u_y⟩∂⟨u⟩/∂y of each phase (..., ny, 3). sigma_p_line: Σ^p with the
    contact part along the branches; n_vol: n⟨V_p⟩ (for ``zeta_b_p_<i>_line``, see the module
    docstring).
    """
    eps = 1.0 - phi
    inside = np.nonzero(~near_wall)[0]
    ref = int(inside[-1]) if len(inside) else len(y) - 1
    out: dict[str, np.ndarray] = {}
    for name, i in DIRECTIONS.items():
        dsf = np.gradient(sigma_f[..., :, i, 1], y, axis=-1, edge_order=2)
        dsp = np.gradient(sigma_p[..., :, i, 1], y, axis=-1, edge_order=2)
        f = {
            "inertia": rho_f * eps * f_conv[..., i],
            "stress": eps * dsf,
            "f1": -forces["n_f1"][..., i],
            "weight": rho_f * eps * g[i],
        }
        f["zeta_b"] = f["stress"] + f["f1"] + f["weight"] - f["inertia"]
        p = {
            "inertia": rho_p * phi * p_conv[..., i],
            "stress": dsp,
            "buoyancy": forces["buoyancy"][..., i],
            "f1": forces["n_f1"][..., i],
            "weight": rho_p * phi * g[i],
        }
        # φ∂Σ^f + n⟨f_1⟩ = n⟨f_h⟩: the error needs only the total force, so it is defined
        # for DEM-only runs too (no fluid stress, no split, n⟨f_h⟩ = 0)
        p["zeta_b"] = p["stress"] + forces["n_fh"][..., i] + p["weight"] - p["inertia"]
        dsl = np.gradient(sigma_p_line[..., :, i, 1], y, axis=-1, edge_order=2)
        out[f"bal_p_{name}_weight_centres"] = rho_p * n_vol * g[i]
        out[f"zeta_b_p_{name}_line"] = (dsl + forces["n_fh"][..., i] + rho_p * n_vol * g[i]
                                        - rho_p * n_vol * p_conv[..., i])
        for phase, terms in (("f", f), ("p", p)):
            for term, value in terms.items():
                key = f"zeta_b_{phase}_{name}" if term == "zeta_b" else f"bal_{phase}_{name}_{term}"
                out[key] = value
        slope_f = f["inertia"] + forces["n_fh"][..., i] - rho_f * eps * g[i]
        slope_p = p["inertia"] - forces["n_fh"][..., i] - rho_p * phi * g[i]
        for phase, slope, sigma in (("f", slope_f, sigma_f), ("p", slope_p, sigma_p)):
            computed = sigma[..., :, i, 1]
            integrated = _integrate_down(y, slope, computed, ref)
            out[f"Sigma_{phase}_{name}y_int"] = integrated
            out[f"zeta_ic_{phase}_{name}"] = integrated - computed
    return out
