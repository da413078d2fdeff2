"""``bedload bench threading``: the coupled step under each threading setting, alone and busy.

The threading layer and OpenMP's wait policy are fixed when a process starts its thread pool,
so each setting runs in a fresh process (``python -m bedload.bench.threads THREADS``) that
times ``STEPS`` coupled steps of the reduced box (``reference_model`` at d/Δx = 5, the bedload
scene's scheme) after a warm-up and prints its median. The settings alternate, ``ROUNDS``
times, so that the machine's drift falls on all of them alike. Each entry is run twice: as the
machine is (the load average is in the file), and "busy", with one single-threaded competing
process running for the whole measurement, once at the lowest priority (nice 19: what a
user's editor or a background job does) and once at the benchmark's own (nice 0: another run,
a test suite, a shared node). Entries: ``ms_per_step_median`` (median over rounds of each
round's median step); ``competitor_nice`` is None for the runs without a competitor.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from typing import Any

from bedload.bench import bench_scene
from bedload.bench.coupled import reference_model
from bedload.coupling import BEDLOAD_SCHEME

STEPS = 15
ROUNDS = 5
SETTINGS = (
    {"name": "2 threads, OpenMP passive (default)", "threads": 2, "env": {}},
    {"name": "2 threads, OpenMP spinning", "threads": 2, "env": {"OMP_WAIT_POLICY": "ACTIVE"}},
    # GOMP_SPINCOUNT overrides the wait policy's spin count (libgomp): spin briefly, then sleep.
    *({"name": f"2 threads, OpenMP spin count {n:.0e}", "threads": 2,
       "env": {"GOMP_SPINCOUNT": str(n)}} for n in (10000, 30000, 100000)),
    {"name": "2 threads, workqueue", "threads": 2, "env": {"NUMBA_THREADING_LAYER": "workqueue"}},
    {"name": "1 thread", "threads": 1, "env": {}},
)
COMPETITOR = "while True: pass"


def _child(threads: int, steps: int) -> dict[str, Any]:
    """Runs in the fresh process: the median step of the reduced box, in ms."""
    import numba

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    model = reference_model(5, params=BEDLOAD_SCHEME)
    for _ in range(2):
        model.time_step(model.stable_dt())
    times = []
    for _ in range(steps):
        start = time.perf_counter()
        model.time_step(model.stable_dt())
        times.append(time.perf_counter() - start)
    return {"ms": 1e3 * statistics.median(times), "layer": numba.threading_layer(),
            "threads": numba.get_num_threads()}


def _measure(setting: dict[str, Any], steps: int) -> dict[str, Any]:
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "NUMBA_THREADING_LAYER")}
    env.update(setting["env"])
    out = subprocess.run([sys.executable, "-m", "bedload.bench.threads", str(setting["threads"]),
                          str(steps)], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _rounds(competitor_nice: int | None, steps: int, rounds: int) -> list[dict[str, Any]]:
    """Every setting ``rounds`` times, alternating; a competing process at ``competitor_nice``
    (relative to this process; None: none) runs throughout."""
    competitor = None
    if competitor_nice is not None:
        competitor = subprocess.Popen([sys.executable, "-c", COMPETITOR],
                                      preexec_fn=lambda: os.nice(competitor_nice))
    try:
        results: dict[str, list[float]] = {s["name"]: [] for s in SETTINGS}
        layers: dict[str, str] = {}
        loads = []
        for _ in range(rounds):
            for setting in SETTINGS:
                got = _measure(setting, steps)
                results[setting["name"]].append(got["ms"])
                layers[setting["name"]] = got["layer"]
                loads.append(os.getloadavg()[0])
    finally:
        if competitor is not None:
            competitor.kill()
            competitor.wait()
    threads = {s["name"]: s["threads"] for s in SETTINGS}
    busy = competitor_nice is not None
    condition = (f"one competing process at nice {competitor_nice}" if busy
                 else "no competing process started")
    return [{"label": f"{name}, {condition}", "setting": name, "busy": busy,
             "competitor_nice": competitor_nice, "threads": threads[name],
             "threading_layer": layers[name],
             "ms_per_step_median": statistics.median(values), "ms_per_step_rounds": values,
             "load_average_range": [min(loads), max(loads)], "steps": steps}
            for name, values in results.items()]


@bench_scene("threading")
def run(quick: bool) -> list[dict[str, Any]]:
    """Every setting alone and busy (module docstring); quick: one round of 2 steps, alone."""
    if quick:
        return _rounds(None, 2, 1)
    conditions = (None, 19, 0)
    entries = [e for nice in conditions for e in _rounds(nice, STEPS, ROUNDS)]
    for nice in conditions:
        group = [e for e in entries if e["competitor_nice"] == nice]
        best = min(e["ms_per_step_median"] for e in group)
        for e in group:
            e["ratio_to_best"] = e["ms_per_step_median"] / best
    return entries


if __name__ == "__main__":
    print(json.dumps(_child(int(sys.argv[1]), int(sys.argv[2]))))
