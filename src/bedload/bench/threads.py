"""``bedload bench threading``: the coupled step under each threading setting, alone and busy.

The threading layer and OpenMP's wait policy are fixed when a process starts its thread pool,
so each setting runs in a fresh process (``python -m bedload.bench.threads THREADS``) that
times ``STEPS`` coupled steps of the reduced box (``reference_model`` at d/Δx = 5, the bedload
scene's scheme) after a warm-up and prints its median. The settings alternate, ``ROUNDS``
times, so that the machine's drift falls on all of them alike. Each entry is run twice: as the
machine is (the load average is in the file), and "busy", with one single-threaded competing
process at the lowest priority running for the
whole measurement (what a user's editor, another run or a shared node does to a 2-core
machine). Entries: ``ms_per_step_median`` (median over rounds of each round's median step).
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
ROUNDS = 3
SETTINGS = (
    {"name": "2 threads, OpenMP passive (default)", "threads": 2, "env": {}},
    {"name": "2 threads, OpenMP spinning", "threads": 2, "env": {"OMP_WAIT_POLICY": "ACTIVE"}},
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
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "NUMBA_THREADING_LAYER")}
    env.update(setting["env"])
    out = subprocess.run([sys.executable, "-m", "bedload.bench.threads", str(setting["threads"]),
                          str(steps)], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _rounds(busy: bool, steps: int, rounds: int) -> list[dict[str, Any]]:
    competitor = None
    if busy:
        competitor = subprocess.Popen([sys.executable, "-c", COMPETITOR],
                                      preexec_fn=lambda: os.nice(19))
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
    return [{"label": f"{name}, {'one competing process' if busy else 'no competing process started'}",
             "setting": name, "busy": busy, "threads": threads[name],
             "threading_layer": layers[name],
             "ms_per_step_median": statistics.median(values), "ms_per_step_rounds": values,
             "load_average_range": [min(loads), max(loads)], "steps": steps}
            for name, values in results.items()]


@bench_scene("threading")
def run(quick: bool) -> list[dict[str, Any]]:
    """Every setting alone and busy (module docstring); quick: one round of 2 steps, alone."""
    if quick:
        return _rounds(False, 2, 1)
    entries = _rounds(False, STEPS, ROUNDS) + _rounds(True, STEPS, ROUNDS)
    for busy in (False, True):
        group = [e for e in entries if e["busy"] == busy]
        best = min(e["ms_per_step_median"] for e in group)
        for e in group:
            e["ratio_to_best"] = e["ms_per_step_median"] / best
    return entries


if __name__ == "__main__":
    print(json.dumps(_child(int(sys.argv[1]), int(sys.argv[2]))))
