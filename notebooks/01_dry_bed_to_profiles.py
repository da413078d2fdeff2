# %% [markdown]
# # 01 · A dry bed of grains, from the DEM to mesoscale profiles
#
# The first step of the initialisation of Fry *et al.*, *Phys. Rev. Fluids* **9**, 024304 (2024),
# Sec. II C: 170 grains (uniform 5 % diameter dispersion, density ratio r = ρ_p/ρ_f = 2.5) fall in a
# periodic 4d × 4d column onto a rough wall of fixed half-grains and come to rest under gravity.
#
# * **Microscale (Sec. II B).** Newton's equations (4)–(5) for each grain with a linear
#   spring–dashpot normal contact (restitution e = 0.7, contact time t_col), a tangential spring
#   (k_t/k_n = 0.2857) capped by Coulomb friction μ = 0.25, integrated by a Gear
#   predictor–corrector at Δt_DEM = t_col/50.
# * **Mesoscale (Sec. III).** The run file is coarse-grained with Jackson's Gaussian kernel,
#   eq. (11), of width h_g = d: solid fraction φ (eq. 13), number density n (eq. 14) and the
#   granular stress Σ^p (eq. 22) with its contact part n⟨s^s⟩^p (eq. 24).
# * **Check.** In a dry bed at rest the vertical granular momentum balance, eq. (46), reduces
#   to ∂Σ^p_yy/∂y + ρ_p φ g_y = 0: the divergence of the contact stress carries the weight.
#
# Units: d, ρ_f and √(d/g) (g = 1 along −y). The calls are the ones behind
# `bedload run configs/dem_bed.toml` and `bedload upscale runs/dem_bed.h5 --hg 1`.
# Variable names are those of `docs/profiles.md`.
#
# **Quick mode** (`BEDLOAD_NOTEBOOK_QUICK=1`, used by CI) keeps the 170 grains but takes
# t_col = 10⁻² √(d/g) instead of the paper's 10⁻³: ten times fewer DEM steps, contacts a hundred
# times softer. The overlaps of the bed at rest stay far below 10⁻³ d (printed below), and the
# bulk solid fraction moves by less than 0.01 (0.597 against 0.604 in one pair of runs).

# %%
import os
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import bedload

# Quick mode (what CI runs): BEDLOAD_NOTEBOOK_QUICK=1 shrinks the problem.
QUICK = os.environ.get("BEDLOAD_NOTEBOOK_QUICK", "0") == "1"
# The source checkout holding configs/ (BEDLOAD_ROOT, else the checkout bedload runs from).
ROOT = Path(os.environ.get("BEDLOAD_ROOT", Path(bedload.__file__).resolve().parents[2]))
if not (ROOT / "configs").is_dir():
    raise FileNotFoundError(f"no configs/ under {ROOT}: set BEDLOAD_ROOT to the bedload checkout")
print(f"bedload {bedload.__version__} from {ROOT}; QUICK = {QUICK}")

# %% [markdown]
# ## 1. The configuration
#
# `configs/dem_bed.toml` is the paper's bed. `Config.replace` returns a re-validated copy; the run
# file goes to `runs/` under the current directory.

# %%
config = bedload.load_config(ROOT / "configs" / "dem_bed.toml")
changes = {"run": {"output": "runs/01_dem_bed.h5", "snapshot_interval": 1.0}}
if QUICK:
    changes["contact"] = {"t_col": 1e-2}
config = config.replace(**changes)
print(f"scene kind {config.kind}: {config.grains.count} grains, box {config.box.lx} d x {config.box.lz} d, "
      f"t_col = {config.contact.t_col:g}")
for name, value in config.derived.items():
    print(f"  {name:>12} = {value:.6g}")

# %% [markdown]
# ## 2. Settle the bed
#
# `build_simulation(config).run()` is all `bedload run` does. The `dem_bed` scene stops as soon as
# the kinetic energy per grain falls below `settle.threshold` (10⁻⁶ m g d); its last snapshot is
# the bed at rest.

# %%
start = time.perf_counter()
simulation = bedload.build_simulation(config)
simulation.run()
settle_wall_s = time.perf_counter() - start
print(f"wall time {settle_wall_s:.1f} s (including numba compilation on a first run)")

# %%
run_path = Path(config.run.output)
with bedload.open_run(run_path) as run:
    series = run.series
    snapshot_times = run.snapshot_times
    scales = run.scales
    diameters = run.static["particles/diameter"]
    mobile = run.static["particles/mobile"].astype(bool)
print("scales:", scales)
print(f"{mobile.sum()} mobile grains, {(~mobile).sum()} fixed half-grains of the rough wall; "
      f"{len(snapshot_times)} snapshots up to t = {snapshot_times[-1]:g}")
print(f"largest overlap: {series['max_overlap'].max():.2e} d over the run (impacts), "
      f"{series['max_overlap'][-1]:.2e} d in the bed at rest")

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.5))
ax1.semilogy(series["t"], series["kinetic_energy"] / mobile.sum())
ax1.set_xlabel(r"$t\ /\ \sqrt{d/g}$")
ax1.set_ylabel("translational kinetic energy per grain")
ax1.set_title("settling")
ax2.plot(series["t"], series["contacts"])
ax2.set_xlabel(r"$t\ /\ \sqrt{d/g}$")
ax2.set_ylabel("open contacts")
fig.tight_layout()

# %% [markdown]
# ## 3. Upscale the bed at rest
#
# `bedload.upscale(path, hg=...)` returns an `xarray.Dataset` over the height y. The window holds
# only the last snapshot (a single sample: the 95 % bands collapse onto the profile). Heights
# within 3 h_g of a wall or of the top of the fixed grains are flagged `near_wall`: there the
# kernel is truncated and the balances are not expected to close. Without transport the bed
# height `h_bed` is where φ falls to half its maximum.

# %%
HG = 1.0  # h_g = d, as in the paper's main results
t_rest = float(snapshot_times[-1])
t_before = float(snapshot_times[-2])
profiles = bedload.upscale(run_path, hg=HG, window=(0.5 * (t_before + t_rest), t_rest))
y = profiles.y.values
near_wall = profiles.near_wall.values
h_bed = profiles.attrs["h_bed"]
print(f"{profiles.attrs['samples']} sample at t = {t_rest:g}; h_bed = {h_bed:.2f} d "
      f"({profiles.attrs['h_bed_method']}); {len(y)} heights")
profiles[["phi", "n", "Sigma_p_yy", "zeta_b_p_y"]]

# %% [markdown]
# ### Solid fraction and number density (eqs. 13–15)
#
# φ integrates the kernel over each grain's volume (all grains, the fixed half-grains included);
# n counts the centres of the mobile grains. Eq. (15), φ ≈ n V_p, holds in the bulk up to
# O((d/2h_g)²) and fails near the rough wall, whose grains are in φ but not in n.

# %%
volume = float(np.mean(np.pi * diameters[mobile] ** 3 / 6))  # mean grain volume V_p
fig, ax = plt.subplots(figsize=(5, 5))
ax.plot(profiles.phi, y, label=r"$\phi$ (eq. 13)")
ax.plot(profiles.n * volume, y, "--", label=r"$n\,\overline{V_p}$ (eqs. 14-15)")
ax.axhspan(y[near_wall & (y < h_bed)].min(), y[near_wall & (y < h_bed)].max(), color="0.9",
           label="near_wall (below the bed)")
ax.axhline(h_bed, color="k", lw=0.8, ls=":", label=r"$h_{bed}$")
ax.set_xlabel("solid fraction")
ax.set_ylabel(r"$y\ /\ d$")
ax.set_ylim(0, h_bed + 3)
ax.legend(loc="center left")
fig.tight_layout()

# %% [markdown]
# ### The vertical granular balance (eq. 46)
#
# Written by `upscale` term by term (`bal_p_y_<term>`, with ζ_b = RHS − LHS in `zeta_b_p_y`). For a
# dry bed at rest the inertia, the fluid–particle force and the buoyancy vanish, and the stress
# divergence ∂Σ^p_yy/∂y (`bal_p_y_stress`) must balance the apparent weight −ρ_p φ g_y
# (`−bal_p_y_weight`; in a fluid it would be (ρ_p − ρ_f) φ |g|). Integrated from the top,
# Σ^p_yy(y) = −ρ_p |g| ∫_y φ dy'. Locally the balance errs by up to about 12 % of the local weight
# (printed below), while its bulk mean closes to a few per cent at most: the centre-point
# kernel of eq. (24) meets the layering of the random bed (docs/upscale.md).

# %%
rho_p_g = scales["density_ratio"] * scales["rho_f"] * abs(scales["g"][1])
weight_above = rho_p_g * (np.trapezoid(profiles.phi, y) - np.concatenate(
    [[0.0], np.cumsum(0.5 * (profiles.phi.values[1:] + profiles.phi.values[:-1]) * np.diff(y))]))

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 5), sharey=True)
ax1.plot(profiles.bal_p_y_stress, y, label=r"$\partial\Sigma^p_{yy}/\partial y$")
ax1.plot(-profiles.bal_p_y_weight, y, "--", label=r"apparent weight $-\rho_p\phi g_y$")
ax1.plot(profiles.zeta_b_p_y, y, lw=0.8, label=r"$\zeta_b^{p,y}$")
ax1.set_xlabel(r"force density / $\rho_f g$")
ax1.set_ylabel(r"$y\ /\ d$")
ax1.set_title("eq. (46), local")
ax2.plot(-profiles.Sigma_p_yy, y, label=r"$-\Sigma^p_{yy}$ (eq. 22)")
ax2.plot(-profiles.Sigma_p_yy_contact, y, ":", label="contact part (eq. 24)")
ax2.plot(weight_above, y, "--", label=r"$\rho_p |g| \int_y \phi\, dy'$")
ax2.set_xlabel(r"stress / $\rho_f g d$")
ax2.set_title("integrated")
for ax in (ax1, ax2):
    ax.axhline(h_bed, color="k", lw=0.8, ls=":")
    ax.axhspan(0, y[near_wall & (y < h_bed)].max(), color="0.9")
    ax.legend(loc="upper right", fontsize=8)
ax1.set_ylim(0, h_bed + 3)
fig.tight_layout()

# %% [markdown]
# ## 4. Bulk numbers
#
# The bulk is the bed below h_bed − d and outside `near_wall`. A random packing of frictional
# spheres settled under gravity lies between random loose (≈ 0.55) and random close (≈ 0.64)
# packing; the paper's bed sits near 0.6. The mean of ζ_b^{p,y} over the bulk, relative to the
# mean apparent weight, measures how well eq. (46) closes away from the local layering errors.

# %%
bulk = ~near_wall & (y < h_bed - 1.0)
phi_bulk = float(profiles.phi.values[bulk].mean())
mean_weight = float(-profiles.bal_p_y_weight.values[bulk].mean())
balance_error = abs(float(profiles.zeta_b_p_y.values[bulk].mean())) / mean_weight
local_error = float(np.max(np.abs(profiles.zeta_b_p_y.values[bulk]) / -profiles.bal_p_y_weight.values[bulk]))
pressure_positive = bool((profiles.P_p.values[bulk] > 0).all())
print(f"bulk solid fraction        {phi_bulk:.4f}  ({bulk.sum()} heights, y in "
      f"[{y[bulk].min():.2f}, {y[bulk].max():.2f}] d)")
print(f"bulk mean |zeta_b^p,y|     {balance_error:.2%} of the apparent weight")
print(f"largest local |zeta_b^p,y| {local_error:.1%} of the local apparent weight")
print(f"granular pressure P^p > 0 in the bulk: {pressure_positive}")
