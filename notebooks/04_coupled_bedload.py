# %% [markdown]
# # 04 · A tiny coupled bedload run, upscaled
#
# The full system of Fry *et al.*, *Phys. Rev. Fluids* **9**, 024304 (2024): a granular bed on a
# rough wall sheared by a laminar Couette flow, the fluid resolved around every grain by the
# immersed boundary method (Sec. II A, eqs. 1–3) and the grains moved by the DEM (Sec. II B,
# eqs. 4–7, hydrodynamic force and torque from the IBM). The initial state follows Sec. II C:
# dry settling, then the bed held fixed while the Couette flow becomes steady, then release at
# t = 0. The run file is then coarse-grained (Sec. III) into phase fractions, phase velocities
# (eqs. 16–17), stresses (eqs. 21–24) and the momentum balances (eqs. 42–49).
#
# Units: d, 1/Γ̇, ρ_f, so η_f = 1/Re_p. `configs/demo.toml` is the paper's reference physics
# (Re_p = 1, θ = 0.67, r = 2.5) in a 4 × 10 × 4 d box at d/Δx = 5 with 85 grains, run to
# t = 40/Γ̇ (longer runs of this scene go unstable near t = 55/Γ̇: docs/coupling.md, Known problems).
#
# **Quick mode** (`BEDLOAD_NOTEBOOK_QUICK=1`, what CI runs) shrinks it to a 4 × 6.6 × 4 d box with
# 40 grains (a bed about 2.5 d thick under 4 d of clear fluid), a fixed-bed Couette phase of at
# most 2/Γ̇, t = 5/Γ̇ after release and h_g = d/2 (with h_g = d the whole of so thin a bed would
# lie within 3 h_g of the wall grains, where the kernel is truncated): the flow is far from the statistically steady state the paper averages
# over ([550, 1300]/Γ̇). The profiles below show what the pipeline produces, not converged
# rheology.

# %%
import os
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numba
import numpy as np

import bedload

# Quick mode (what CI runs): BEDLOAD_NOTEBOOK_QUICK=1 shrinks the problem.
QUICK = os.environ.get("BEDLOAD_NOTEBOOK_QUICK", "0") == "1"
# The source checkout holding configs/ (BEDLOAD_ROOT, else the checkout bedload runs from).
ROOT = Path(os.environ.get("BEDLOAD_ROOT", Path(bedload.__file__).resolve().parents[2]))
if not (ROOT / "configs").is_dir():
    raise FileNotFoundError(f"no configs/ under {ROOT}: set BEDLOAD_ROOT to the bedload checkout")
print(f"bedload {bedload.__version__}; QUICK = {QUICK}")

# %% [markdown]
# ## 1. The configuration
#
# `Config.replace` merges the changes into the demo and re-validates them; `config.derived` holds
# the numbers that follow (Ga, St, the Stokes velocity, cells, DEM steps...).
#
# On grids of a few thousand cells a parallel numba region costs more than it saves, and far
# more when the other cores are busy; one thread is asked for (`run.threads = 1`) and, since the
# coupled scene does not apply that key itself yet, set here as well.

# %%
config = bedload.load_config(ROOT / "configs" / "demo.toml")
changes = {"run": {"output": "runs/04_coupled.h5", "threads": 1}}
if QUICK:
    changes = {
        "run": {**changes["run"], "t_end": 5.0, "snapshot_interval": 0.5, "checkpoint_interval": 0.0},
        "geometry": {"box": [4.0, 6.6, 4.0], "fluid_thickness": 4.0},
        "particles": {"count": 40},
        "init": {"couette_max_time": 2.0},
    }
config = config.replace(**changes)
numba.set_num_threads(config.run.threads)
for name in ("Re_p", "theta", "Ga", "St", "V_s", "fluid_thickness", "top_wall_speed", "dx", "cells",
             "particles", "dem_steps"):
    print(f"  {name:>16} = {config.derived[name]:.5g}")

# %% [markdown]
# ## 2. Run it
#
# `simulation.prepare()` performs the initialisation (settling and the fixed-bed Couette phase;
# `run()` calls it itself if it has not run, and skips it when resuming from a checkpoint);
# `run()` then advances the coupled loop from the release to `t_end`, writing series every
# `series_interval` and snapshots (particles, contacts, x–z plane means of the fluid) every
# `snapshot_interval`, and (full mode) a checkpoint every `checkpoint_interval`, from which
# `simulation.run(resume=CHECKPOINT)` (CLI: `bedload run CONFIG --resume CHECKPOINT`) continues
# a run that was stopped.

# %%
start = time.perf_counter()
simulation = bedload.build_simulation(config)
simulation.prepare()
init_wall_s = time.perf_counter() - start
simulation.run()
run_wall_s = time.perf_counter() - start - init_wall_s
print(f"initialisation {init_wall_s:.1f} s, coupled run {run_wall_s:.1f} s wall")

run_path = Path(config.run.output)
with bedload.open_run(run_path) as run:
    series = run.series
    snapshot_times = run.snapshot_times
print(f"{len(series['t'])} series rows, {len(snapshot_times)} snapshots; "
      f"max |div u| {np.max(series['max_divergence']):.1e}, max CFL {np.max(series['cfl']):.2f}, "
      f"max overlap {np.max(series['max_overlap']):.1e} d")

# %% [markdown]
# ## 3. Upscale
#
# The window is the second half of the run (the paper's default [550, t_max] does not exist in
# so short a run); h_g = d as in the paper's main results, d/2 in quick mode (Appendix C compares
# them). The granular flux q(t) = Σ V_p u_px/(L_x L_z) and its running mean
# f_conv of eq. (8) come with the profiles.

# %%
t_end = float(snapshot_times[-1])
HG = 0.5 if QUICK else 1.0
profiles = bedload.upscale(run_path, hg=HG, window=(0.5 * t_end, t_end))
y = profiles.y.values
moving = ~profiles.near_wall.values
q_mean = profiles.attrs["q_mean"]
phi_max = float(profiles.phi.values.max())
print(f"{profiles.attrs['samples']} samples in [{profiles.attrs['t0']:g}, {profiles.attrs['t1']:g}]; "
      f"h_bed = {profiles.attrs['h_bed']:.2f} d ({profiles.attrs['h_bed_method']}); "
      f"q_mean = {q_mean:.3g} d^2 Gamma; max phi {phi_max:.3f}")

fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(profiles.t_series, profiles.q_series, label="q(t)")
ax.plot(profiles.t_series, profiles.q_conv, label=r"$f_{conv}$ (eq. 8)")
ax.set_xlabel(r"$t\,\dot\Gamma$")
ax.set_ylabel(r"$q\ /\ \dot\Gamma d^2$")
ax.legend()
fig.tight_layout()

# %% [markdown]
# ### Profiles (cf. Figs. 2–4 of the paper)
#
# Left: φ (eq. 13). Middle: fluid- and particle-phase velocities ⟨u_x⟩^f, ⟨u_px⟩^p (eqs. 16–17)
# in units of Γ̇d. Right: shear stresses; in a steady state the total
# Σ^f_xy + Σ^p_xy (eq. 27) is uniform over the height and equals the wall stress. Grey: within
# 3 h_g of a wall, where the kernel is truncated.

# %%
fig, axes = plt.subplots(1, 3, figsize=(12, 4.5), sharey=True)
axes[0].plot(profiles.phi, y)
axes[0].set_xlabel(r"$\phi$")
axes[1].plot(profiles.u_f, y, label=r"$\langle u_x\rangle^f$")
axes[1].plot(profiles.u_p, y, "--", label=r"$\langle u_{px}\rangle^p$")
axes[1].set_xlabel(r"velocity / $\dot\Gamma d$")
axes[1].legend()
axes[2].plot(profiles.Sigma_f_xy, y, label=r"$\Sigma^f_{xy}$")
axes[2].plot(profiles.Sigma_p_xy, y, label=r"$\Sigma^p_{xy}$")
axes[2].plot(profiles.Sigma_tot_xy, y, "k", label="total (eq. 27)")
axes[2].set_xlabel(r"stress / $\rho_f \dot\Gamma^2 d^2$")
axes[2].legend(fontsize=8)
axes[0].set_ylabel(r"$y\ /\ d$")
for ax in axes:
    ax.axhspan(y[0], y[~moving & (y < 0.5 * y[-1])].max(), color="0.9")
    ax.axhspan(y[~moving & (y > 0.5 * y[-1])].min(), y[-1], color="0.9")
    ax.axhline(profiles.attrs["h_bed"], color="k", lw=0.8, ls=":")
fig.tight_layout()

# %% [markdown]
# ### Vertical momentum balances (eqs. 42 and 46)
#
# Fluid: 0 = ε ∂Σ^f_yy/∂y − n⟨f_1⟩^p_y + ρ_f ε g_y (plus inertia); grains: the granular stress
# divergence, the generalized buoyancy φ ∂Σ^f_yy/∂y, the drag n⟨f_1⟩^p_y and the weight ρ_p φ g_y.
# `zeta_b_<phase>_y` is what is left (RHS − LHS); the paper reports |ζ_b^{f,y}| ≤ 7.3 % of ρ_f g
# away from the walls for its long averages.
#
# Expect much larger residuals at the bed surface here, for two known reasons. The run is a short
# transient, and the ∂/∂t terms are not part of eqs. (42)–(49). And the balance errs by about
# p₀ ∂(φ − nV_p)/∂y, where p₀ is the absolute pressure at the bed (docs/upscale.md, "Pressure
# gauge"): the centre-point kernel puts a grain's −pV_p at its centre while the fluid's −(1 − α)p
# spreads over its volume. The coupled run files refer the hydrostatic pressure to the lid, so p₀
# is several ρ_f g d at the bed, and h_g = d/2 makes φ − nV_p four times larger than h_g = d does.

# %%
g = abs(config.derived["g"])
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.5), sharey=True)
for term in ("stress", "f1", "weight", "inertia"):
    ax1.plot(profiles[f"bal_f_y_{term}"] / g, y, label=term)
ax1.plot(profiles.zeta_b_f_y / g, y, "k", lw=0.8, label=r"$\zeta_b^{f,y}$")
ax1.set_title("fluid, eq. (42)")
for term in ("stress", "buoyancy", "f1", "weight", "inertia"):
    ax2.plot(profiles[f"bal_p_y_{term}"] / g, y, label=term)
ax2.plot(profiles.zeta_b_p_y / g, y, "k", lw=0.8, label=r"$\zeta_b^{p,y}$")
ax2.set_title("grains, eq. (46)")
ax1.set_ylabel(r"$y\ /\ d$")
for ax in (ax1, ax2):
    ax.set_xlabel(r"force density / $\rho_f g$")
    ax.axhspan(y[0], y[~moving & (y < 0.5 * y[-1])].max(), color="0.9")
    ax.axhspan(y[~moving & (y > 0.5 * y[-1])].min(), y[-1], color="0.9")
    ax.legend(fontsize=7)
fig.tight_layout()
zeta = np.abs(profiles.zeta_b_f_y.values) / g
worst = int(np.nanargmax(np.where(moving, zeta, np.nan)))
print(f"max |zeta_b^f,y| off the walls: {zeta[worst]:.1%} of rho_f g at y = {y[worst]:.2f} d "
      f"(h_bed = {profiles.attrs['h_bed']:.2f} d; paper, long averages: <= 7.3 %)")
