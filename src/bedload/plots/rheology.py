"""Rheology figure families (Figs. 7, 8, 10-16 of Fry et al. 2024) with the paper's curves.

Each family takes profiles files (``.h5``) and optionally one fits file (``.json`` from
``bedload fit``), or a sweep record (``<runs>/sweep.json`` of ``bedload sweep``: the profiles and
fits of its cases, ``bedload.sweep.results.plot_inputs``); points of the static zone and near the
walls are not drawn (Sec. IV B).
Markers follow Table I: the marker gives theta, the colour Re_p.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bedload.errors import BedloadError
from bedload.plots import figure_family
from bedload.rheology import laws
from bedload.rheology.command import FITS_FORMAT, read_json_file
from bedload.rheology.profiles import Profiles, read_profiles
from bedload.sweep.results import RECORD_FORMAT, plot_inputs

P = laws.PAPER
MARKERS = {0.11: "+", 0.22: "x", 0.33: "*", 0.4: "o", 0.5: "s", 0.67: "D"}
COLOURS = {0.1: "black", 1.0: "tab:blue", 10.0: "tab:red"}


def _inputs(paths: Sequence[Path]) -> tuple[list[Profiles], dict[str, Any] | None]:
    profiles = [read_profiles(p) for p in paths if p.suffix != ".json"]
    documents = [p for p in paths if p.suffix == ".json"]
    if len(documents) > 1:
        raise BedloadError("give at most one fits file or sweep record")
    if not documents:
        return profiles, None
    data = read_json_file(documents[0], "fits file or sweep record", (FITS_FORMAT, RECORD_FORMAT))
    if data["format"] == RECORD_FORMAT:
        more, data = plot_inputs(data, documents[0])
        profiles += more
    return profiles, data


def _need_profiles(profiles: list[Profiles], family: str) -> None:
    if not profiles:
        raise BedloadError(f"figure family {family!r} needs at least one profiles file")


def _style(p: Profiles) -> dict[str, Any]:
    marker = MARKERS.get(round(p.theta, 2), "^")
    colour = COLOURS.get(round(p.re_p, 2), "tab:green")
    filled = marker not in "+x*"
    return {"marker": marker, "color": colour, "linestyle": "none", "markersize": 4,
            "markerfacecolor": "none" if filled else colour,
            "label": f"Re_p={p.re_p:g}, θ={p.theta:g}"}


def _moving(p: Profiles, *names: str) -> list[np.ndarray]:
    keep = ~p.get("static") & ~p.get("near_wall")
    columns = [p.get(n, "this figure") for n in names]
    for c in columns:
        keep &= np.isfinite(c)
    return [c[keep] for c in columns]


def _case_fit(fits: dict[str, Any] | None, p: Profiles, name: str) -> dict[str, Any] | None:
    if fits is None:
        return None
    for case in fits["cases"]:
        if case["source"] == p.source or (
            np.isclose(case["Re_p"], p.re_p) and np.isclose(case["theta"], p.theta)
        ):
            entry = case["fits"].get(name)
            return None if entry is None or "error" in entry else entry
    return None


def _case_parameters(fits: dict[str, Any], fit: str, name: str) -> list[tuple[dict, float, list]]:
    """(case, value, [[minus], [plus]]) of parameter ``name`` of ``fit`` for each fitted case."""
    out = []
    for case in fits["cases"]:
        entry = case["fits"].get(fit)
        if not entry or "error" in entry:
            continue
        par = entry["parameters"][name]
        out.append((case, par["value"],
                    [[par["value"] - par["ci_low"]], [par["ci_high"] - par["value"]]]))
    return out


def _value(entry: dict[str, Any], name: str) -> float:
    return float(entry["parameters"][name]["value"])


def _save(fig: Any, output: Path, name: str) -> list[Path]:
    path = output / f"{name}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return [path]


def _figure(ncols: int, width: float = 4.2) -> tuple[Any, Any]:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, ncols, figsize=(width * ncols, 3.8), squeeze=False)
    return fig, axes[0]


def _against_phi(paths: Sequence[Path], family: str, name: str) -> tuple[Any, Any]:
    """One log-y panel of ``name`` against phi for every profiles file."""
    profiles, _ = _inputs(paths)
    _need_profiles(profiles, family)
    fig, (ax,) = _figure(1, 5.5)
    for p in profiles:
        ax.semilogy(*_moving(p, "phi", name), **_style(p))
    return fig, ax


@figure_family("fluid-viscosity", help="Figs. 7-8(a): eta_eq_f/eta_f against phi, eqs. 28, 32, 52")
def draw_fluid_viscosity(paths: Sequence[Path], output: Path) -> list[Path]:
    profiles, fits = _inputs(paths)
    _need_profiles(profiles, "fluid-viscosity")
    fig, (ax, inset) = _figure(2)
    phi = np.linspace(0.0, 0.6, 200)
    small = np.linspace(0.0, 0.15, 50)
    for p in profiles:
        x, eta = _moving(p, "phi", "eta_eq_f")
        ax.semilogy(x, eta, **_style(p))
        inset.plot(x[x <= 0.15], eta[x <= 0.15], **_style(p))
        entry = _case_fit(fits, p, "beta")
        beta = _value(entry, "beta") if entry else float(laws.beta_from_re_theta(p.re_p, p.theta))
        colour = _style(p)["color"]
        ax.semilogy(phi, laws.gibilaro(phi, beta), color=colour, lw=0.8)
        inset.plot(small, laws.fluid_viscosity_small_phi(small, beta), "--", color=colour, lw=0.8)
    ax.semilogy(phi, laws.einstein(phi), "k--", label="Einstein (28)")
    ax.semilogy(phi, laws.gibilaro(phi), "k-", label=f"Gibilaro (32), β = {P['beta_gibilaro']:g}")
    ax.set(xlabel="φ", ylabel="η_eq^f / η_f", title="(1-φ)^-β, β fitted or eq. (51)")
    inset.set(xlabel="φ", ylabel="η_eq^f / η_f", title="small φ: eq. (52)")
    ax.legend(fontsize=6)
    return _save(fig, output, "fluid_viscosity")


@figure_family("beta", help="Fig. 8(b-c): fitted beta against theta and the scaling of eq. 51")
def draw_beta(paths: Sequence[Path], output: Path) -> list[Path]:
    _, fits = _inputs(paths)
    if fits is None:
        raise BedloadError("figure family 'beta' needs a fits file from `bedload fit`")
    fig, (ax, scaling) = _figure(2)
    for case, value, err in _case_parameters(fits, "beta", "beta"):
        style = {"marker": MARKERS.get(round(case["theta"], 2), "^"),
                 "color": COLOURS.get(round(case["Re_p"], 2), "tab:green")}
        ax.errorbar(case["theta"], value, yerr=err, **style)
        x = case["density_ratio"] * case["theta"] * np.sqrt(case["Re_p"])
        scaling.errorbar(x, value - P["beta0"], yerr=err, **style)
    x = np.logspace(-1.5, 1.2, 50)
    scaling.loglog(x, P["a"] * x ** (2 / 3), "k--", label=f"a = {P['a']:g} (eq. 51)")
    scaling.loglog(x, x ** (2 / 3), "k:", label="a = 1")
    fitted = fits["global"].get("beta_scaling", {})
    if fitted and "error" not in fitted:
        b0, a = _value(fitted, "beta0"), _value(fitted, "a")
        scaling.loglog(x, a * x ** (2 / 3) + b0 - P["beta0"], "g-",
                       label=f"fit: β0 = {b0:.3f}, a = {a:.3f}")
    ax.set(xlabel="θ", ylabel="β", title="β per case (95 % intervals)")
    scaling.set(xlabel="r θ √Re_p", ylabel=f"β - β0 (β0 = {P['beta0']:g})")
    scaling.legend(fontsize=7)
    return _save(fig, output, "beta")


@figure_family("granular", help="Figs. 10-11: phi(K), mu(K), mu(phi) with eqs. 37-39")
def draw_granular(paths: Sequence[Path], output: Path) -> list[Path]:
    profiles, fits = _inputs(paths)
    if fits is not None and "granular_cases" in fits:  # a sweep record: the cases of Fig. 11
        profiles = [p for p in profiles if any(np.isclose(p.re_p, re_p) and np.isclose(p.theta, theta)
                                               for re_p, theta in fits["granular_cases"])]
        if not profiles:
            raise BedloadError("the sweep record has no case in its granular fits (θ above "
                               "Fig. 11's threshold, readable profiles)")
    _need_profiles(profiles, "granular")
    fig, (a_phi, a_mu, a_muphi) = _figure(3)
    for p in profiles:
        phi, k, mu = _moving(p, "phi", "K", "mu_eq_p")
        style = _style(p)
        a_phi.semilogx(k, phi, **style)
        a_mu.semilogx(k, mu, **style)
        a_muphi.plot(phi, mu, **style)
    k = np.logspace(-5, 2, 200)
    phi = np.linspace(0.05, P["phi_c"], 200)
    a_phi.semilogx(k, laws.phi_of_k(k), "r-", label=f"(37) φc = {P['phi_c']:g}, b = {P['b']:g}")
    a_phi.semilogx(k, laws.phi_of_k(k, b=1.0), "k--", lw=0.8, label="b = 1 (Boyer et al.)")
    a_mu.semilogx(k, laws.mu_of_k(k, mu2=P["mu2_case_a"], sqrt_k0=P["sqrt_k0_case_a"]), "r-",
                  label=f"(38) Fig. 10: μ2 = {P['mu2_case_a']:g}, √K0 = {P['sqrt_k0_case_a']:g}")
    a_mu.semilogx(k, laws.mu_of_k(k), "g--", label=f"(38) Fig. 11: μ2 = {P['mu2']:g}, √K0 = {P['sqrt_k0']:g}")
    a_muphi.plot(phi, laws.GRANULAR_CASE_A.mu_of_phi(phi), "r-", label="(39) Fig. 10")
    a_muphi.plot(phi, laws.mu_of_phi(phi), "g--", label="(39) Fig. 11")
    if fits is not None:
        phik, muk = fits["global"].get("phi_k"), fits["global"].get("mu_k")
        if phik and "error" not in phik:
            a_phi.semilogx(k, laws.phi_of_k(k, _value(phik, "phi_c"), _value(phik, "b")), "b:",
                           label="fit, all cases")
        if muk and "error" not in muk:
            pars = [_value(muk, n) for n in ("mu1", "mu2", "sqrt_k0")]
            a_mu.semilogx(k, laws.mu_of_k(k, *pars), "b:", label="fit, all cases")
    a_phi.set(xlabel="K", ylabel="φ")
    a_mu.set(xlabel="K", ylabel="μ_eq^p")
    a_muphi.set(xlabel="φ", ylabel="μ_eq^p")
    for ax in (a_phi, a_mu, a_muphi):
        ax.legend(fontsize=6)
    return _save(fig, output, "granular")


@figure_family("mixture-viscosity", help="Figs. 12, 14(a): eta_eq_m/eta_f against phi")
def draw_mixture_viscosity(paths: Sequence[Path], output: Path) -> list[Path]:
    fig, ax = _against_phi(paths, "mixture-viscosity", "eta_eq_m")
    phi = np.linspace(0.0, 0.6, 300)
    ax.semilogy(phi, laws.einstein(phi), "k:", label="Einstein (28)")
    ax.semilogy(phi, laws.batchelor_green(phi), "k--", label="Batchelor & Green (29)")
    ax.semilogy(phi, laws.krieger_dougherty(phi), "r--", label="Krieger & Dougherty (30)")
    ax.semilogy(phi, laws.model_bgp(phi), "b--", label="BGP, eq. (56) Re_p = 0")
    ax.semilogy(phi, laws.model_bgp(phi, reading="table"), "b:", label="BGP, Table II (b = 1)")
    ax.set(xlabel="φ", ylabel="η_eq^m / η_f", ylim=(0.8, 1e3))
    ax.legend(fontsize=6)
    return _save(fig, output, "mixture_viscosity")


@figure_family("phi-m", help="Fig. 14(b): Krieger-Dougherty phi_m fitted per case")
def draw_phi_m(paths: Sequence[Path], output: Path) -> list[Path]:
    _, fits = _inputs(paths)
    if fits is None:
        raise BedloadError("figure family 'phi-m' needs a fits file from `bedload fit`")
    fig, (ax,) = _figure(1, 5.0)
    values = []
    for case, value, err in _case_parameters(fits, "phi_m", "phi_m"):
        values.append(value)
        ax.errorbar(case["theta"], value, yerr=err, fmt="v",
                    color=COLOURS.get(round(case["Re_p"], 2), "tab:green"))
    ax.axhline(P["phi_m_mean"], color="k", ls="--", label=f"paper mean {P['phi_m_mean']:g}")
    if values:
        ax.axhline(float(np.mean(values)), color="g", ls=":", label="mean of these fits")
    ax.set(xlabel="θ", ylabel="φ_m (eq. 30)")
    ax.legend(fontsize=7)
    return _save(fig, output, "phi_m")


@figure_family("mixture-friction", help="Fig. 13: mu_eq_m against J and K")
def draw_mixture_friction(paths: Sequence[Path], output: Path) -> list[Path]:
    profiles, _ = _inputs(paths)
    _need_profiles(profiles, "mixture-friction")
    fig, (a_j, a_k) = _figure(2)
    for p in profiles:
        j, k, mu = _moving(p, "J", "K", "mu_eq_m")
        a_j.loglog(j, mu, **_style(p))
        a_k.loglog(k, mu, **_style(p))
    j = np.logspace(-5, 1, 200)
    a_j.loglog(j, laws.suspension_friction(j), "k:", label=f"μ^BGP = J + 5/2 φm √J, φm = {P['phi_m_suspension']:g}")
    phi = np.linspace(0.02, 0.6, 300)
    pressure = laws.pressure_ratio_eq57(phi)
    beta_a = float(laws.beta_from_re_theta(1.0, 0.67))
    mu_p = laws.GRANULAR_CASE_A.mu_of_phi(phi)
    mu_m = laws.mixture_friction(laws.gibilaro(phi, beta_a), pressure, mu_p)
    a_j.loglog(1.0 / pressure, mu_m, "r-", label="(32)+(51)+(39)+(57), Re_p = 1, θ = 0.67")
    a_j.set(xlabel="J", ylabel="μ_eq^m")
    a_k.set(xlabel="K", ylabel="μ_eq^m")
    a_j.legend(fontsize=6)
    return _save(fig, output, "mixture_friction")


@figure_family("friction-viscosity", help="Fig. 15: F = P^p/(eta_f gamma_dot) against phi")
def draw_friction_viscosity(paths: Sequence[Path], output: Path) -> list[Path]:
    fig, ax = _against_phi(paths, "friction-viscosity", "F")
    phi = np.linspace(0.005, 0.6, 300)
    ax.semilogy(phi, laws.pressure_ratio_eq56(phi, 0.0), "b-", label="(56), Re_p = 0")
    ax.semilogy(phi, laws.pressure_ratio_eq57(phi), "g-", label="(57)")
    ax.set(xlabel="φ", ylabel="F = P^p / (η_f γ̇)")
    ax.legend(fontsize=6)
    return _save(fig, output, "friction_viscosity")


@figure_family("mixture-models", help="Fig. 16: Table II models against the measured eta_eq_m")
def draw_mixture_models(paths: Sequence[Path], output: Path) -> list[Path]:
    profiles, _ = _inputs(paths)
    _need_profiles(profiles, "mixture-models")
    fig, axes = _figure(4, 3.4)
    titles = ["(a) KD", "(b) BGP", "(c) F: (55)+(56)", "(d) FLBC: (55)+(57)"]
    for p in profiles:
        phi, measured = _moving(p, "phi", "eta_eq_m")
        keep = phi < P["phi_c"]
        phi, measured = phi[keep], measured[keep]
        beta = float(laws.beta_from_re_theta(p.re_p, p.theta, p.density_ratio))
        models = laws.table2_models(phi, p.re_p, beta, p.density_ratio).values()
        for ax, predicted in zip(axes, models, strict=True):
            ax.loglog(measured, predicted, **_style(p))
    line = np.logspace(0, 3, 10)
    for ax, title in zip(axes, titles, strict=False):
        ax.loglog(line, line, "k-", lw=0.8)
        ax.loglog(line, 2 * line, "k--", lw=0.6)
        ax.loglog(line, 0.5 * line, "k--", lw=0.6)
        ax.set(xlabel="η_eq^m / η_f (measured)", ylabel="model", title=title)
    return _save(fig, output, "mixture_models")
