"""Time the coupled step of this checkout against another commit, side by side on one machine.

    python scripts/bench_against.py BASE_COMMIT [--rounds 3] [--steps 10] [--busy]
                                    [--this-scheme bedload|converged]

BASE_COMMIT is checked out into a git worktree (``.bench-worktrees/<commit>``, kept for its numba
cache); each round runs, in fresh processes and alternately, the same measurement with this
checkout's ``src`` and the base's on PYTHONPATH: the bedload scene's default scheme (three
forcing subloops, each but the last ended by a projection) on the reference box (d/Δx = 10)
and on the reduced box (d/Δx = 5), ``--steps`` steps at the Δt the model chooses after two
warm-up steps. ``--this-scheme converged`` times this checkout with the converged forcing's
bed form instead (``CAPPED_HYDRO_SCHEME`` with the markers placed once per fluid step, the
viscous terms factored, CFL 1) against the base's default. ``--busy`` keeps one single-threaded competing process at the lowest priority
running throughout (``--busy-nice 0``: at the benchmark's own priority). Writes
``src/bedload/data/benchmarks/coupled_against_<commit>[_converged][_busy_nice<N>].json`` (medians over
rounds of wall time per step and per simulated 1/Γ̇, their ratio base/this, load averages, CPU);
``bedload bench --report`` puts it into docs/performance.md.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import json, statistics, sys, time
from bedload.bench.coupled import reference_model
from bedload.coupling import CouplingParameters
cells_per_d, steps, scheme = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
if scheme == "converged":  # this checkout only: the base has no converged forcing
    from bedload.bench.coupled import CAPPED_HYDRO_ONCE
    model = reference_model(cells_per_d, viscous="factored", cfl=1.0, params=CAPPED_HYDRO_ONCE)
else:
    model = reference_model(cells_per_d, params=CouplingParameters(forcing_subloops=3,
                                                                    subloop_projection=True))
for _ in range(2):
    model.time_step(model.stable_dt())
walls, dts = [], []
for _ in range(steps):
    dt = model.stable_dt()
    start = time.perf_counter()
    model.time_step(dt)
    walls.append(time.perf_counter() - start)
    dts.append(dt)
print(json.dumps({"ms_per_step": 1e3 * statistics.median(walls),
                  "wall_s_per_time_unit": sum(walls) / sum(dts), "dt": statistics.median(dts)}))
"""


SCHEME_LABELS = {"bedload": "bedload scheme",
                 "converged": "converged forcing (capped, hydro, markers once, factored, CFL 1)"}


def measure(tree: Path, cache: Path, cells_per_d: int, steps: int, scheme: str) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "NUMBA_CACHE_DIR": str(cache)}
    env.pop("OMP_WAIT_POLICY", None)  # each tree's own default
    out = subprocess.run([sys.executable, "-c", CHILD, str(cells_per_d), str(steps), scheme],
                         env=env, capture_output=True, text=True, check=True, cwd=tree)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("base")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--busy", action="store_true")
    parser.add_argument("--this-scheme", choices=tuple(SCHEME_LABELS), default="bedload",
                        help="what this checkout runs (the base runs its bedload scheme)")
    parser.add_argument("--busy-nice", type=int, default=19, metavar="N",
                        help="niceness of the competing process (default 19, the lowest priority; "
                        "0: the same priority as the benchmark)")
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "--short", args.base], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout.strip()
    base = ROOT / ".bench-worktrees" / commit
    if not base.exists():
        subprocess.run(["git", "worktree", "add", "--detach", str(base), commit], cwd=ROOT,
                       check=True)
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout.strip()
    trees = {"this": (ROOT, ROOT / ".bench-worktrees" / "numba-this"),
             "base": (base, base / ".numba-cache")}
    schemes = {"this": args.this_scheme, "base": "bedload"}
    competitor = None
    if args.busy:
        competitor = subprocess.Popen([sys.executable, "-c", "while True: pass"],
                                      preexec_fn=lambda: os.nice(args.busy_nice))
    results: dict[tuple[str, int], list[dict]] = {}
    loads = []
    try:
        for cells_per_d in (10, 5):
            for name, (tree, cache) in trees.items():  # compile outside the timed rounds
                measure(tree, cache, cells_per_d, 1, schemes[name])
            for _ in range(args.rounds):
                for name, (tree, cache) in trees.items():
                    results.setdefault((name, cells_per_d), []).append(
                        measure(tree, cache, cells_per_d, args.steps, schemes[name]))
                    loads.append(os.getloadavg()[0])
    finally:
        if competitor is not None:
            competitor.kill()
            competitor.wait()
    sys.path.insert(0, str(ROOT / "src"))
    from bedload.bench import machine_info

    entries = []
    for cells_per_d in (10, 5):
        med = {name: {k: statistics.median(r[k] for r in results[(name, cells_per_d)])
                      for k in ("ms_per_step", "wall_s_per_time_unit", "dt")}
               for name in trees}
        for name in trees:
            entries.append({
                "label": f"{'this' if name == 'this' else 'base'} ({head if name == 'this' else commit}), "
                         f"d/dx = {cells_per_d}, {SCHEME_LABELS[schemes[name]]}"
                         + (f", competitor at nice {args.busy_nice}" if args.busy else ""),
                "commit": head if name == "this" else commit, "cells_per_d": cells_per_d,
                "busy": args.busy, **med[name],
                "ms_per_step_rounds": [r["ms_per_step"] for r in results[(name, cells_per_d)]],
                "speedup_vs_base": med["base"]["wall_s_per_time_unit"] / med[name]["wall_s_per_time_unit"],
            })
    machine = {**machine_info(), "load_average_range": [min(loads), max(loads)]}
    busy = f"_busy_nice{args.busy_nice}" if args.busy else ""
    scheme = "" if args.this_scheme == "bedload" else f"_{args.this_scheme}"
    target = (ROOT / "src" / "bedload" / "data" / "benchmarks"
              / f"coupled_against_{commit}{scheme}{busy}.json")
    target.write_text(json.dumps({"machine": machine, "scenes": entries}, indent=1) + "\n")
    for e in entries:
        print(f"{e['label']}: {e['ms_per_step']:.1f} ms per step, {e['wall_s_per_time_unit']:.2f} s "
              f"per 1/Γ̇, ×{e['speedup_vs_base']:.2f} against the base")
    print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
