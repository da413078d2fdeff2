# %% [markdown]
# # 03 · Verifying the fluid solver: error against resolution, and what accuracy costs
#
# The fluid half of the solver of Fry *et al.*, *Phys. Rev. Fluids* **9**, 024304 (2024),
# Sec. II A: the incompressible Navier–Stokes equations (eqs. 1–2, without the IBM forcing here)
# on a staggered (MAC) grid with second-order centred differences, a low-storage Runge–Kutta /
# Crank–Nicolson time step and a pressure projection solved directly (docs/fluid.md). A
# second-order method must show errors falling as Δx² and Δt².
#
# 1. the registered validation case `fluid_taylor_green` (`bedload validate fluid_taylor_green`),
#    run through `bedload.validation.run_case`, and its error against resolution from its records;
# 2. the same vortex run as a user would run it (config → `build_simulation` → run file), at
#    several resolutions, timing each: accuracy against wall time;
# 3. the speed–accuracy information the package keeps: full-form records and the benchmark of
#    the reference box.
#
# The decaying Taylor–Green vortex u = U sin x cos y e^{−2νt}, v = −U cos x sin y e^{−2νt} is an
# exact solution in a 2π-periodic box; its kinetic energy decays as e^{−4νt}.
# **Quick mode** (`BEDLOAD_NOTEBOOK_QUICK=1`) runs the quick form of the case and a shorter sweep.

# %%
import json
import os
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import bedload
from bedload.validation import all_cases, read_records, run_case

# Quick mode (what CI runs): BEDLOAD_NOTEBOOK_QUICK=1 shrinks the problem.
QUICK = os.environ.get("BEDLOAD_NOTEBOOK_QUICK", "0") == "1"
# The source checkout holding configs/ (BEDLOAD_ROOT, else the checkout bedload runs from).
ROOT = Path(os.environ.get("BEDLOAD_ROOT", Path(bedload.__file__).resolve().parents[2]))
if not (ROOT / "configs").is_dir():
    raise FileNotFoundError(f"no configs/ under {ROOT}: set BEDLOAD_ROOT to the bedload checkout")
print(f"bedload {bedload.__version__}; QUICK = {QUICK}")

# %% [markdown]
# ## 1. The registered case
#
# A case declares its reference, its tolerance (fixed from measured convergence before any
# comparison) and its quick and full forms; `run_case` returns one record per compared quantity.

# %%
CASE = "fluid_taylor_green"
case = all_cases()[CASE]
print(case.title)
print("reference:", case.reference_source)
print("tolerance:", case.tolerance_note)
print("quick form:", dict(case.quick), "| full form:", dict(case.full))
start = time.perf_counter()
tg_records = run_case(CASE, quick=QUICK)
print(f"\n{len(tg_records)} records in {time.perf_counter() - start:.1f} s "
      f"({'quick' if QUICK else 'full'} form)")
for r in tg_records:
    print(f"  {'pass' if r.passed else 'FAIL'}  {r.quantity:<45} {r.value:10.4g}  "
          f"(reference {r.reference:g}, tolerance {r.tolerance:g})")

# %%
space = next(r for r in tg_records if "resolutions" in r.parameters)
time_ = next(r for r in tg_records if "steps" in r.parameters)
n, e_n = np.array(space.parameters["resolutions"]), np.array(space.parameters["errors"])
m, e_m = np.array(time_.parameters["steps"]), np.array(time_.parameters["errors"])

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
ax1.loglog(n, e_n, "o-", label="max velocity error at t = 1")
ax1.loglog(n, e_n[0] * (n / n[0]) ** -2.0, "k--", label=r"$\propto \Delta x^2$")
ax1.set_xlabel("cells per side N")
ax1.set_ylabel(r"$\max |u - u_{exact}|\ /\ U$")
ax1.set_title("space (CFL 0.2)")
ax2.loglog(m, e_m, "o-", label=f"{time_.parameters['grid']}$^2$ cells vs 16x smaller steps")
ax2.loglog(m, e_m[0] * (m / m[0]) ** -2.0, "k--", label=r"$\propto \Delta t^2$")
ax2.set_xlabel("time steps to t = 1")
ax2.set_title("time")
for ax in (ax1, ax2):
    ax.legend(fontsize=8)
fig.tight_layout()

# %% [markdown]
# ## 2. The same vortex through the run API, timed
#
# `configs/validation/fluid_taylor_green.toml` at N × N × 1 cells (`Config.replace`), one numba
# thread: on grids this small a parallel region costs more than it saves, and much more when the
# other cores are busy. The error is that of the energy decay, |E(t)/E(0) · e^{4νt} − 1| at t = 1,
# read from the run file's `/series/kinetic_energy`. A first run at N = 8 compiles the kernels so
# that the timings measure the solver only; wall times on a shared machine are noisy.

# %%
base = bedload.load_config(ROOT / "configs" / "validation" / "fluid_taylor_green.toml")
L = base.grid.box[0]
nu = base.fluid.viscosity


def taylor_green_run(cells: int) -> tuple[float, float, int]:
    """(relative error of the energy decay at t_end, wall time in s, time steps) at cells^2."""
    config = base.replace(grid={"cells": [cells, cells, 1], "box": [L, L, L / cells]},
                          run={"output": f"runs/03_tg_{cells}.h5", "threads": 1})
    start = time.perf_counter()
    bedload.build_simulation(config).run()
    wall = time.perf_counter() - start
    with bedload.open_run(config.run.output) as run:
        series = run.series
    t, energy = series["t"], series["kinetic_energy"]
    error = abs(energy[-1] / energy[0] * np.exp(4 * nu * t[-1]) - 1.0)
    return float(error), wall, len(t) - 1


taylor_green_run(8)  # compile
sweep_cells = [16, 32, 64] if QUICK else [16, 32, 64, 128, 256]
sweep = [taylor_green_run(c) for c in sweep_cells]
sweep_errors = [s[0] for s in sweep]
sweep_orders = [float(np.log(sweep_errors[i] / sweep_errors[i + 1]) / np.log(sweep_cells[i + 1] / sweep_cells[i]))
                for i in range(len(sweep_cells) - 1)]
print(f"{'N':>5} {'steps':>6} {'energy error':>13} {'wall (s)':>9} {'us/(cell step)':>15}")
for c, (err, wall, steps) in zip(sweep_cells, sweep, strict=True):
    print(f"{c:5d} {steps:6d} {err:13.3e} {wall:9.3f} {1e6 * wall / (c * c * steps):15.3f}")
print("observed orders:", ", ".join(f"{p:.3f}" for p in sweep_orders))

# %%
walls = [s[1] for s in sweep]
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
ax1.loglog(sweep_cells, sweep_errors, "o-")
ax1.loglog(sweep_cells, sweep_errors[0] * (np.array(sweep_cells) / sweep_cells[0]) ** -2.0, "k--",
           label=r"$\propto N^{-2}$")
ax1.set_xlabel("cells per side N")
ax1.set_ylabel(r"$|E(1)/E(0)\, e^{4\nu} - 1|$")
ax1.legend()
ax2.loglog(walls, sweep_errors, "o-")
for c, w, e in zip(sweep_cells, walls, sweep_errors, strict=True):
    ax2.annotate(f"N = {c}", (w, e), textcoords="offset points", xytext=(5, 5), fontsize=8)
ax2.set_xlabel("wall time (s)")
ax2.set_ylabel("energy-decay error")
ax2.set_title("speed against accuracy")
fig.tight_layout()

# %% [markdown]
# Halving Δx divides the error by four; at a fixed CFL it also halves Δt, so in 2-D the cost grows
# as N³ and the error falls as N⁻²: the error drops only as (wall time)^(−2/3) once the fixed
# costs per step no longer dominate. Pick the coarsest grid that meets the accuracy a question
# needs.
#
# ## 3. Speed–accuracy information kept by the package
#
# `bedload validate` writes the full-form records of every case to
# `docs/validation/records/<case>.json`; `bedload validate --report` turns them into
# `docs/validation.md` and the speed–accuracy chart `docs/validation/speed_accuracy.png`.
# `bedload bench fluid` measures the cost per cell and step on the reference box
# (40 × 200 × 40 cells, Δx = d/10), in `benchmarks/results/fluid.json` (`docs/performance.md`).

# %%
full_records = [r for r in read_records(ROOT / "docs" / "validation" / "records")
                if r.case.startswith("fluid_")]
print(f"{len(full_records)} full-form fluid records, {sum(r.passed for r in full_records)} passed")
print(f"{'case':<24} {'quantity':<48} {'value':>10} {'resolution':>10} {'wall (s)':>8}")
for r in full_records:
    wall = "-" if r.wall_s is None else f"{r.wall_s:.2f}"
    print(f"{r.case:<24} {r.quantity[:48]:<48} {r.value:10.4g} {str(r.resolution):>10} {wall:>8}")

bench_path = ROOT / "benchmarks" / "results" / "fluid.json"
if bench_path.is_file():
    bench = json.loads(bench_path.read_text())
    print(f"\nreference box benchmark ({bench['machine'].get('date', '?')}, "
          f"1-min load {bench['machine'].get('load_average_1min', float('nan')):.1f}):")
    for s in bench["scenes"]:
        print(f"  {s['label']:<58} {s['ms_per_step']:7.1f} ms/step {s['ns_per_cell_step']:6.0f} ns/(cell step) "
              f"{s['wall_s_per_time_unit']:6.1f} s per 1/Gamma")
