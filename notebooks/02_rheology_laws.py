# %% [markdown]
# # 02 · Rheological laws against the paper's numbers, and a fit with confidence intervals
#
# The constitutive laws of Fry *et al.*, *Phys. Rev. Fluids* **9**, 024304 (2024), Sec. III D and
# IV B, as implemented in `bedload.rheology.laws`, checked against the numbers the paper
# publishes, then fitted (`bedload.rheology.fits`) to synthetic profiles drawn from known laws
# (`bedload.rheology.synthetic`) to show what the 95 % confidence intervals mean.
#
# 1. the fluid-phase viscosity η_eq^f/η_f = (1 − φ)^−β (eq. 32) and the scaling of β, eq. (51);
# 2. the mixture viscosity models of Table II (KD, BGP, F, FLBC; eqs. 30, 55–57);
# 3. the granular laws φ(K) (eq. 37), μ(K) (eq. 38) and their combination μ(φ) (eq. 39);
# 4. fits of β, φ_m, (φ_c, b) and (μ₁, μ₂, √K₀) with their intervals, and the coverage of those
#    intervals over repeated draws.
#
# Viscosities are ratios to η_f; units d, 1/Γ̇, ρ_f. Where the paper contradicts itself the laws
# follow the equations and `reading="table"` gives Table II's reading (docs/rheology.md).
# **Quick mode** (`BEDLOAD_NOTEBOOK_QUICK=1`) only draws fewer synthetic profiles in §4.

# %%
import os
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from scipy import stats

import bedload
from bedload.rheology import fits, laws, synthetic

# Quick mode (what CI runs): BEDLOAD_NOTEBOOK_QUICK=1 shrinks the problem.
QUICK = os.environ.get("BEDLOAD_NOTEBOOK_QUICK", "0") == "1"
# The source checkout holding configs/ (BEDLOAD_ROOT, else the checkout bedload runs from).
ROOT = Path(os.environ.get("BEDLOAD_ROOT", Path(bedload.__file__).resolve().parents[2]))
if not (ROOT / "configs").is_dir():
    raise FileNotFoundError(f"no configs/ under {ROOT}: set BEDLOAD_ROOT to the bedload checkout")
print(f"bedload {bedload.__version__}; QUICK = {QUICK}")
print("published parameters used as defaults:", laws.PAPER)

# %% [markdown]
# ## 1. The β scaling, eq. (51)
#
# Each case's fluid-phase viscosity follows (1 − φ)^−β (eq. 32) with a β that grows with the
# Shields number θ and the particle Reynolds number Re_p. Eq. (51) collapses them:
#
# β = β₀ + a (rθ√Re_p)^{2/3} = β₀ + a r^{2/3} θ Ga^{2/3} = β₀ + a r^{2/3} Re_p Ga^{−4/3},
# with β₀ = 0.565, a = 0.85 and Ga = √(Re_p/θ).
#
# The paper quotes three per-case fits of its simulations (Sec. IV B 1): β = 1.71 for
# (Re_p, θ) = (1, 0.67) (Fig. 7), 0.83 for (0.1, 0.22) and 3.24 for (10, 0.67) (Fig. 8a; Fig. 8's
# caption swaps θ and Ga of the second case). The scaling is a fit across all cases, so it is
# expected to match them to a few per cent, not exactly.

# %%
PUBLISHED_BETA = {(1.0, 0.67): 1.71, (0.1, 0.22): 0.83, (10.0, 0.67): 3.24}  # Sec. IV B 1
beta_table = []
for (re_p, theta), paper_fit in PUBLISHED_BETA.items():
    ga = float(laws.galileo(re_p, theta))
    forms = [float(laws.beta_from_re_theta(re_p, theta)), float(laws.beta_from_theta_ga(theta, ga)),
             float(laws.beta_from_re_ga(re_p, ga))]
    beta_table.append({"Re_p": re_p, "theta": theta, "Ga": ga, "eq51": forms[0],
                       "forms_spread": max(forms) - min(forms), "paper_fit": paper_fit})
print(f"{'Re_p':>5} {'theta':>6} {'Ga':>5} {'eq. (51)':>9} {'3 forms spread':>15} {'paper fit':>10} {'rel. diff':>9}")
for row in beta_table:
    print(f"{row['Re_p']:5g} {row['theta']:6g} {row['Ga']:5.2f} {row['eq51']:9.3f} {row['forms_spread']:15.1e} "
          f"{row['paper_fit']:10.2f} {row['eq51'] / row['paper_fit'] - 1:+9.1%}")

# %% [markdown]
# Across the 16 cases of Table I (read from `configs/table1/*.toml`), Fig. 8(c): β − β₀ against
# rθ√Re_p with the 2/3 power law (a = 0.85 dashed, a = 1 dotted). The length scale of eq. (52),
# l_g/d = √(a/β₀) r^{1/3} Ga^{−2/3}, spans "0.4 ≲ l_g/d ≲ 3" in the text.

# %%
cases = sorted({(c.physics.reynolds, c.physics.shields)
                for c in map(bedload.load_config, sorted((ROOT / "configs" / "table1").glob("*.toml")))})
r = laws.PAPER["r"]
re_all = np.array([c[0] for c in cases])
theta_all = np.array([c[1] for c in cases])
ga_all = laws.galileo(re_all, theta_all)
lg = laws.mixing_length(ga_all)
print(f"{len(cases)} cases of Table I; l_g/d from {lg.min():.2f} to {lg.max():.2f} (paper: 0.4 to 3)")

x = np.geomspace(0.05, 10, 100)
fig, ax = plt.subplots(figsize=(5.5, 4))
ax.loglog(x, 0.85 * x ** (2 / 3), "k--", label=r"$a = 0.85$ (eq. 51)")
ax.loglog(x, x ** (2 / 3), "k:", label=r"$a = 1$")
ax.loglog(r * theta_all * np.sqrt(re_all), laws.beta_from_re_theta(re_all, theta_all) - laws.PAPER["beta0"],
          "o", mfc="none", label="eq. (51) at the Table I cases")
for row in beta_table:
    ax.loglog(r * row["theta"] * np.sqrt(row["Re_p"]), row["paper_fit"] - laws.PAPER["beta0"], "r*", ms=10)
ax.plot([], [], "r*", ms=10, label="paper's per-case fits")
ax.set_xlabel(r"$r\theta\sqrt{Re_p}$")
ax.set_ylabel(r"$\beta - \beta_0$")
ax.legend(fontsize=8)
fig.tight_layout()

# %% [markdown]
# ## 2. Mixture viscosity: the models of Table II
#
# For case A, (Re_p, θ) = (1, 0.67), with β from the third form of eq. (51) as in Table II:
#
# * **KD** Krieger–Dougherty, eq. (30), φ_m = 0.62;
# * **BGP** Boyer *et al.*: 1 + (5/2)φ/(1 − φ/φ_c) + μ^p(φ) F(φ, Re_p = 0) (the text; Table II's
#   reading takes b = 1 in F);
# * **F** eq. (55) with F of eq. (56): (1 − φ)^−β + μ^p(φ)(1 + αr Re_p)(bφ/(φ_c − φ))²;
# * **FLBC** eq. (55) with F of eq. (57); Table II's reading multiplies only the first term of F
#   by μ^p.
#
# The paper measures η_eq^m = 2.67 η_f and η_eq^f = 1.84 η_f at φ = 0.3 for h_g = d
# (Appendix B); the latter is (1 − 0.3)^−1.71, the law of Fig. 7.

# %%
RE_A, THETA_A = 1.0, 0.67
beta_a = float(laws.beta_from_re_ga(RE_A, laws.galileo(RE_A, THETA_A)))
models = {
    "KD (eq. 30)": lambda p: laws.model_kd(p),
    "BGP (text, b = 0.7)": lambda p: laws.model_bgp(p),
    "BGP (Table II, b = 1)": lambda p: laws.model_bgp(p, reading="table"),
    "F (eqs. 55-56)": lambda p: laws.model_f(p, RE_A, beta_a),
    "FLBC (eqs. 55, 57)": lambda p: laws.model_flbc(p, beta_a),
    "FLBC (Table II)": lambda p: laws.model_flbc(p, beta_a, reading="table"),
}
ETA_M_MEASURED = 2.67  # Appendix B, phi = 0.3, h_g = d
eta_f_at_0_3 = float(laws.gibilaro(0.3, 1.71))
print(f"beta = {beta_a:.3f}; (1 - 0.3)^-1.71 = {eta_f_at_0_3:.3f} (paper: 1.84)")
model_at_0_3 = {name: float(f(0.3)) for name, f in models.items()}
for name, value in model_at_0_3.items():
    print(f"  {name:<22} eta_M/eta_f at phi = 0.3: {value:6.3f}  (measured / model = {ETA_M_MEASURED / value:.2f})")

phi = np.linspace(0.0, 0.58, 300)
fig, ax = plt.subplots(figsize=(6, 4.5))
for name, f in models.items():
    ax.semilogy(phi, f(phi), label=name)
ax.semilogy(phi, laws.gibilaro(phi, beta_a), "k:", label=r"fluid part $(1-\phi)^{-\beta}$")
ax.semilogy(phi, laws.einstein(phi), "k--", lw=0.8, label="Einstein (eq. 28)")
ax.semilogy([0.3], [ETA_M_MEASURED], "ks", label=r"measured $\eta^m_{eq}$ (App. B)")
ax.set_xlabel(r"$\phi$")
ax.set_ylabel(r"$\eta_M / \eta_f$")
ax.set_ylim(1, 1e3)
ax.legend(fontsize=7)
fig.tight_layout()

# %% [markdown]
# ## 3. Granular laws: φ(K), μ(K), μ(φ)
#
# With K = J + αI² (eq. 36, α = 0.635) the granular phase follows φ = φ_c/(1 + b√K) (eq. 37) and
# μ = μ₁ + (μ₂ − μ₁)/(1 + √(K₀/K)) (eq. 38): (φ_c, b, μ₁, μ₂, √K₀) = (0.615, 0.7, 0.23, 0.75, 0.18)
# for all cases (Fig. 11), μ₂ = 0.8 and √K₀ = 0.15 for case A alone (Fig. 10). Eliminating K gives
# eq. (39), μ(φ); it must equal eq. (38) at K(φ).

# %%
k = np.geomspace(1e-6, 25, 200)
identity_gap = max(
    float(np.max(np.abs(p.mu_of_phi(laws.phi_of_k(k, p.phi_c, p.b)) - laws.mu_of_k(k, p.mu1, p.mu2, p.sqrt_k0))))
    for p in (laws.GRANULAR_ALL_CASES, laws.GRANULAR_CASE_A))
print(f"max |eq. (39) - eq. (38) at K(phi)| = {identity_gap:.1e}")

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
for label, p in (("all cases (Fig. 11)", laws.GRANULAR_ALL_CASES), ("case A (Fig. 10)", laws.GRANULAR_CASE_A)):
    ax1.semilogx(k, laws.phi_of_k(k, p.phi_c, p.b), label=label)
    ax2.semilogx(k, laws.mu_of_k(k, p.mu1, p.mu2, p.sqrt_k0), label=label)
ax1.set_ylabel(r"$\phi$ (eq. 37)")
ax2.set_ylabel(r"$\mu^p_{eq}$ (eq. 38)")
for ax in (ax1, ax2):
    ax.set_xlabel(r"$\mathcal{K}$")
    ax.axvspan(k[0], 1e-5, color="0.9", label=r"static zone $\mathcal{K} \lesssim 10^{-5}$")
    ax.legend(fontsize=8)
fig.tight_layout()

# %% [markdown]
# ## 4. Fits with confidence intervals, on profiles with a known answer
#
# `synthetic_profiles` draws a tanh bed profile φ(y) over 20 d, sets K from the inverse of eq. (37)
# and draws η_eq^f from eq. (32) with β of eq. (51), μ_eq^p from eq. (38) and η_eq^m from eq. (30),
# each with noise smoothed by the kernel of eq. (11) (h_g = d/2), as upscaling correlates it.
# The fits drop the static zone and the near-wall points, then fit in their windows
# (docs/rheology.md). Their 95 % intervals account for the correlation of neighbouring points
# (sandwich covariance, Satterthwaite degrees of freedom).

# %%
truth = synthetic.SyntheticTruth()  # case A: Re_p = 1, theta = 0.67, beta from eq. (51)
setup = synthetic.SyntheticSetup()
SEED = 2024
data = synthetic.synthetic_profiles(truth, setup, seed=SEED)
TRUE = {"beta": truth.beta_value, "phi_m": truth.phi_m, "phi_c": truth.phi_c, "b": truth.b,
        "mu1": truth.mu1, "mu2": truth.mu2, "sqrt_k0": truth.sqrt_k0}
FITS = {"beta": fits.fit_beta, "phi_m": fits.fit_phi_m, "phi_k": fits.fit_phi_k, "mu_k": fits.fit_mu_k}
results = {name: fit(data) for name, fit in FITS.items()}
beta_fit = results["beta"]
print(f"{'parameter':>9} {'truth':>7} {'fit':>7} {'95 % interval':>20}  points  n_eff")
for result in results.values():
    for p in result.parameters.values():
        inside = "ok" if p.ci_low <= TRUE[p.name] <= p.ci_high else "MISSED"
        print(f"{p.name:>9} {TRUE[p.name]:7.3f} {p.value:7.3f} [{p.ci_low:7.3f}, {p.ci_high:7.3f}] {inside:>6}"
              f"  {result.n_points:4d}  {result.n_eff:5.1f}")

# %%
v = data.variables
moving = ~v["static"] & ~v["near_wall"]
fig, axes = plt.subplots(1, 3, figsize=(13, 4))
ph = np.linspace(0.01, 0.5, 100)
axes[0].semilogy(v["phi"][moving], v["eta_eq_f"][moving], ".", ms=3, label="synthetic profile")
axes[0].semilogy(ph, laws.gibilaro(ph, beta_fit.value("beta")), "r", label=f"fit, beta = {beta_fit.value('beta'):.3f}")
axes[0].semilogy(ph, laws.gibilaro(ph, truth.beta_value), "k--", label=f"truth, beta = {truth.beta_value:.3f}")
axes[0].set_xlabel(r"$\phi$"); axes[0].set_ylabel(r"$\eta^f_{eq}/\eta_f$ (eq. 32)")
kk = np.geomspace(1e-5, 25, 100)
pk, mk = results["phi_k"], results["mu_k"]
axes[1].semilogx(v["K"][moving], v["phi"][moving], ".", ms=3)
axes[1].semilogx(kk, laws.phi_of_k(kk, pk.value("phi_c"), pk.value("b")), "r")
axes[1].semilogx(kk, laws.phi_of_k(kk, truth.phi_c, truth.b), "k--")
axes[1].set_xlabel(r"$\mathcal{K}$"); axes[1].set_ylabel(r"$\phi$ (eq. 37)")
axes[2].semilogx(v["K"][moving], v["mu_eq_p"][moving], ".", ms=3)
axes[2].semilogx(kk, laws.mu_of_k(kk, mk.value("mu1"), mk.value("mu2"), mk.value("sqrt_k0")), "r")
axes[2].semilogx(kk, laws.mu_of_k(kk, truth.mu1, truth.mu2, truth.sqrt_k0), "k--")
axes[2].set_xlabel(r"$\mathcal{K}$"); axes[2].set_ylabel(r"$\mu^p_{eq}$ (eq. 38)")
for ax in axes[1:]:
    ax.set_xlim(1e-6, 1e3)  # the fits use 1e-5 <= K <= 25
axes[0].legend(fontsize=8)
fig.tight_layout()

# %% [markdown]
# ### Do the intervals cover the truth 95 % of the time?
#
# Repeat the draw with independent seeds and count how often each interval contains the true
# value. The acceptable range is fixed before looking: the central 99 % of a binomial
# distribution with p = 0.95. Treating the correlated points as independent
# (`correlation_length=0`) gives intervals that are far too narrow. A coverage above the range
# means intervals wider than needed (conservative), below it intervals too narrow. The test of
# this notebook asserts only the β coverage; in one full-mode run (1000 draws) φ_c, μ₁ and √K₀
# came out at 97.0–97.1 %, just above the range [93.1 %, 96.7 %]: slightly conservative.

# %%
n_draws = 200 if QUICK else 1000
rng = np.random.default_rng(99)
covered = {name: 0 for name in TRUE}
covered_independent = {"beta": 0}
start = time.perf_counter()
for _ in range(n_draws):
    draw = synthetic.synthetic_profiles(truth, setup, seed=rng)
    for fit in FITS.values():
        for p in fit(draw).parameters.values():
            covered[p.name] += p.ci_low <= TRUE[p.name] <= p.ci_high
    p = fits.fit_beta(draw, correlation_length=0.0)["beta"]
    covered_independent["beta"] += p.ci_low <= TRUE["beta"] <= p.ci_high
coverage = {name: count / n_draws for name, count in covered.items()}
coverage_independent = {name: count / n_draws for name, count in covered_independent.items()}
low, high = stats.binom.interval(0.99, n_draws, 0.95)
print(f"{n_draws} draws in {time.perf_counter() - start:.1f} s; acceptable coverage "
      f"[{low / n_draws:.1%}, {high / n_draws:.1%}]")
for name, value in coverage.items():
    verdict = "inside" if low / n_draws <= value <= high / n_draws else "OUTSIDE"
    print(f"  {name:>8}: {value:6.1%}  {verdict}")
print(f"  beta with the points taken as independent: {coverage_independent['beta']:.1%}")
