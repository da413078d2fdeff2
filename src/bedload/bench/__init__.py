"""The benchmark registry behind ``bedload bench``.

A benchmark scene is a function ``run(quick: bool) -> list[dict]`` registered with
``@bench_scene(name)`` in a module ``bedload/bench/<name>.py`` (imported automatically). Each
dict is one measured configuration with the keys that apply to it (``scene``,
``cells``, ``particles``, ``threads``, ``ms_per_step``, ``us_per_step``, ``ns_per_cell_step``,
``ns_per_particle_step``, ``wall_s_per_time_unit``, ``wall_s``, ``breakdown``...), medians over
several repetitions. ``run_bench`` adds the machine description and writes
``src/bedload/data/benchmarks/<scene>.json``; ``docs/performance.md`` is generated from those files by
``bedload.bench.report``. Tests never assert wall times.
"""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import platform
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bedload.errors import BedloadError

BenchFunc = Callable[[bool], list[dict[str, Any]]]
_SCENES: dict[str, BenchFunc] = {}
_LOADED = False


def bench_scene(name: str) -> Callable[[BenchFunc], BenchFunc]:
    """Decorator registering a benchmark scene."""

    def register(func: BenchFunc) -> BenchFunc:
        if name in _SCENES:
            raise RuntimeError(f"benchmark scene {name!r} registered twice")
        _SCENES[name] = func
        return func

    return register


def all_scenes() -> dict[str, BenchFunc]:
    global _LOADED
    if not _LOADED:
        for info in pkgutil.iter_modules(__path__):
            if not info.name.startswith("_") and info.name != "report":
                importlib.import_module(f"{__name__}.{info.name}")
        _LOADED = True
    return dict(sorted(_SCENES.items()))


def results_dir() -> Path:
    """``bedload/data/benchmarks``: the result files ship with the package, so that
    ``bedload info``'s wall-time estimate works from any installation."""
    return Path(__file__).resolve().parents[1] / "data" / "benchmarks"


def machine_info() -> dict[str, Any]:
    """What the numbers were measured on."""
    import numba
    import numpy
    import scipy

    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = None
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "load_average_1min": load,
    }


def median_time(func: Callable[[], Any], repeats: int, warmup: int = 1) -> tuple[float, list[float]]:
    """Median wall time of ``func()`` over ``repeats`` calls after ``warmup`` untimed calls."""
    import statistics

    for _ in range(warmup):
        func()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return statistics.median(times), times


def run_bench(
    names: list[str] | None = None,
    json_path: str | Path | None = None,
    quick: bool = False,
    directory: Path | None = None,
) -> dict[str, Any]:
    """Run benchmark scenes, write one result file per scene and optionally a combined file."""
    scenes = all_scenes()
    names = names or list(scenes)
    for n in names:
        if n not in scenes:
            raise BedloadError(
                f"unknown benchmark scene {n!r}; known: {', '.join(scenes) or 'none yet'}"
            )
    machine = machine_info()
    combined: dict[str, Any] = {"machine": machine, "scenes": []}
    directory = directory or results_dir()
    for n in names:
        entries = scenes[n](quick)
        for e in entries:
            e.setdefault("scene", n)
        combined["scenes"].extend(entries)
        if not quick:
            directory.mkdir(parents=True, exist_ok=True)
            doc = {"machine": machine, "scenes": entries}
            (directory / f"{n}.json").write_text(json.dumps(doc, indent=1) + "\n")
    if json_path is not None:
        Path(json_path).write_text(json.dumps(combined, indent=1) + "\n")
    return combined
