"""Names, meanings, units and equations of every variable of the profiles file.

Units are those of the run (bedload scenes: length d, time 1/Γ̇, density ρ_f, so a stress is in
ρ_f d² Γ̇² and η_f = 1/Re_p). ``docs/profiles.md`` is generated from this table
(``python -m bedload.upscaling.variables > docs/profiles_table.md``).
"""

from __future__ import annotations

from bedload.upscaling.stresses import COMPONENTS

STRESS = "ρ_f d² Γ̇²"
FORCE_DENSITY = "ρ_f d Γ̇²"


def _table() -> dict[str, tuple[str, str, str]]:
    v: dict[str, tuple[str, str, str]] = {
        "y": ("height above the bottom of the box (cell centres, refined for small h_g)", "d", ""),
        "phi": ("solid volume fraction φ, all grains (fixed half-grains of the wall included)",
                "1", "13"),
        "eps": ("fluid volume fraction ε = 1 − φ, used in the balances", "1", "12"),
        "eps_ibm": ("ε from the IBM plane means of (1 − α), denominator of ⟨·⟩^f", "1", "12"),
        "n": ("number density of mobile grains", "1/d³", "14"),
        "u_f": ("fluid-phase velocity ⟨u_x⟩^f", "d Γ̇", "16"),
        "u_f_y": ("fluid-phase velocity ⟨u_y⟩^f", "d Γ̇", "16"),
        "u_p": ("particle-phase velocity ⟨u_px⟩^p (NaN where φ ≲ 1e-6)", "d Γ̇", "17"),
        "u_p_y": ("particle-phase velocity ⟨u_py⟩^p", "d Γ̇", "17"),
        "u_vol": ("volume-weighted velocity φ⟨u_px⟩^p + ε⟨u_x⟩^f", "d Γ̇", "50"),
        "u_mix": ("mixture velocity ⟨u_x⟩^m", "d Γ̇", "25"),
        "slip": ("⟨u_x⟩^f − ⟨u_px⟩^p", "d Γ̇", "C2"),
        "nfh_x": ("n⟨f_h⟩^p_x, fluid–particle force", FORCE_DENSITY, "20"),
        "nfh_y": ("n⟨f_h⟩^p_y", FORCE_DENSITY, "20"),
        "buoyancy_x": ("generalized buoyancy φ ∂Σ^f_xy/∂y", FORCE_DENSITY, "20"),
        "buoyancy_y": ("generalized buoyancy φ ∂Σ^f_yy/∂y", FORCE_DENSITY, "20"),
        "nf1_x": ("n⟨f_1⟩^p_x = n⟨f_h⟩^p_x − φ ∂Σ^f_xy/∂y (drag, App. C)", FORCE_DENSITY, "20"),
        "nf1_y": ("n⟨f_1⟩^p_y", FORCE_DENSITY, "20"),
        "drag_rz": ("Richardson–Zaki drag 18 η_f φ slip / (d² (1 − φ)^2.65)", FORCE_DENSITY, "C2"),
        "gamma_dot": ("γ̇ = ∂u_vol/∂y", "Γ̇", "50"),
        "gamma_dot_p": ("γ̇^p = ∂⟨u_px⟩^p/∂y", "Γ̇", "34"),
        "P_p": ("granular pressure −Σ^p_yy (the paper's choice)", STRESS, "53"),
        "P_p_trace": ("granular pressure −(Σ^p_xx + Σ^p_yy + Σ^p_zz)/3", STRESS, "33"),
        "I": ("inertial number abs(γ̇^p) d / √(P^p/ρ_p)", "1", "34"),
        "J": ("viscous number abs(γ̇^p) η_f / P^p", "1", "35"),
        "K": ("K = J + 0.635 I²", "1", "36"),
        "Re_i_p": ("local Reynolds number ρ_f abs(γ̇^p) d² / η_f", "1", "IV B"),
        "eta_eq_f": ("fluid-phase viscosity ½(Σ^f_xy + Σ^f_yx)/γ̇", "ρ_f d² Γ̇ (η_f = 1/Re_p)",
                     "50"),
        "mu_eq_p": ("granular friction ½(Σ^p_xy + Σ^p_yx)/(−Σ^p_yy)", "1", "53"),
        "eta_eq_m": ("mixture viscosity ½(Σ^p_xy + Σ^p_yx + Σ^f_xy + Σ^f_yx)/γ̇", "ρ_f d² Γ̇",
                     "54"),
        "mu_eq_m": ("mixture friction η_eq^f γ̇/P^p + μ_eq^p", "1", "IV B 4"),
        "F": ("friction-to-viscosity parameter P^p/(η_f γ̇)", "1", "55"),
        "static": ("static zone y < h_bed − 4d, excluded from the rheology", "bool", "IV B"),
        "near_wall": ("within 3 h_g of a wall (or of the top of the fixed grains): kernel "
                      "truncated, balances not expected to close", "bool", "11"),
    }
    for c in COMPONENTS:
        v[f"Sigma_f_{c}"] = (f"fluid-phase stress Σ^f_{c}", STRESS, "21")
        v[f"Sigma_f_{c}_pressure"] = (f"−ε⟨p⟩^f δ part of Σ^f_{c}", STRESS, "21")
        v[f"Sigma_f_{c}_viscous"] = (f"ε⟨τ_{c}⟩^f part of Σ^f_{c}", STRESS, "21")
        v[f"Sigma_f_{c}_stresslet"] = (f"n⟨s^f_{c}⟩^p part of Σ^f_{c}", STRESS, "23")
        v[f"Sigma_f_{c}_reynolds"] = (f"−ρ_f ε⟨u'u'⟩^f_{c} part of Σ^f_{c}", STRESS, "21")
        v[f"Sigma_p_{c}"] = (f"granular stress Σ^p_{c}", STRESS, "22")
        v[f"Sigma_p_{c}_contact"] = (f"contact part n⟨s^s_{c}⟩^p", STRESS, "24")
        v[f"Sigma_p_{c}_kinetic"] = (f"kinetic part −ρ_p φ⟨u'_p u'_p⟩^p_{c}", STRESS, "22")
        v[f"Sigma_p_{c}_contact_line"] = (f"contact part with each contact spread along its "
                                          f"branch (NaN without contact lists), {c}", STRESS, "24")
        v[f"Sigma_tot_{c}"] = (f"total stress Σ^f_{c} + Σ^p_{c}", STRESS, "27")
    for a, phase, eqs in (("f", "fluid", ("44", "42")), ("p", "granular", ("48", "46"))):
        for i, eq in zip("xy", eqs, strict=False):
            terms = ["inertia", "stress", "f1", "weight"] + (["buoyancy"] if a == "p" else [])
            for t in terms:
                v[f"bal_{a}_{i}_{t}"] = (f"{phase} {i}-balance term: {t}", FORCE_DENSITY, eq)
            v[f"zeta_b_{a}_{i}"] = (f"{phase} {i}-balance error ζ_b (RHS − LHS)", FORCE_DENSITY, eq)
            if a == "p":
                v[f"bal_p_{i}_weight_centres"] = (f"ρ_p n⟨V_p⟩ g_{i}: weight with the mass at the "
                                                  "centres", FORCE_DENSITY, eq)
                v[f"zeta_b_p_{i}_line"] = (f"granular {i}-balance error with Sigma_p_{i}y_contact_"
                                           "line and the weight at the centres", FORCE_DENSITY, eq)
            v[f"Sigma_{a}_{i}y_int"] = (f"Σ^{a}_{i}y from integrating the {i}-balance from the top",
                                        STRESS, eq)
            v[f"zeta_ic_{a}_{i}"] = (f"integral cumulative error Σ^{a}_{i}y_int − Σ^{a}_{i}y",
                                     STRESS, eq)
    v["t_sample"] = ("times of the snapshots averaged", "1/Γ̇", "8")
    v["q_sample"] = ("granular flux Σ V_p u_px/(L_x L_z) at the sampled snapshots", "d² Γ̇", "")
    v["t_series"] = ("times of the run's time series", "1/Γ̇", "")
    v["q_series"] = ("granular flux time series", "d² Γ̇", "")
    v["q_conv"] = ("f_conv of the flux: mean of q over [t, t_max]", "d² Γ̇", "8")
    return v


VARIABLES = _table()


def markdown_table() -> str:
    """The variables as a markdown table (name, meaning, units, paper equation)."""
    rows = ["| name | meaning | units | eq. |", "| --- | --- | --- | --- |"]
    rows += [f"| `{k}` | {m} | {u} | {e} |" for k, (m, u, e) in VARIABLES.items()]
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    print(markdown_table(), end="")
