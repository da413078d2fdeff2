"""``bedload bench upscale``: 150 snapshots of the reference box upscaled (target <= 30 s).

The run file is synthetic (``bedload.upscaling.synthetic.sheared_bed``) with the sizes of the
reference run: box 4d × 20d × 4d, 40 × 200 × 40 cells (200 x-z planes per snapshot), 170
mobile grains on 16 fixed half-grains, every per-grain and plane array present. Timed: the
``upscale`` call (reading, kernel sums, derivation, 95 % bands) and writing the profiles file,
for h_g = d and h_g = Δy (which refines the output heights 4×). A "step" is one snapshot.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from bedload.bench import bench_scene, median_time
from bedload.upscaling import upscale, write_profiles
from bedload.upscaling.synthetic import sheared_bed

TARGET_S = 30.0
CELLS = 40 * 200 * 40


@bench_scene("upscale")
def run(quick: bool) -> list[dict[str, Any]]:
    snapshots = 20 if quick else 150
    repeats = 1 if quick else 3
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.h5"
        start = time.perf_counter()
        times = 550.0 + 5.0 * np.arange(snapshots)
        sheared_bed(path, times=times)
        generate_s = time.perf_counter() - start
        for hg, label in ((1.0, "150 snapshots, h_g = d"), (0.1, "150 snapshots, h_g = Δy")):
            window = (float(times[0]), float(times[-1]))
            wall, _ = median_time(lambda hg=hg, window=window: upscale(path, hg=hg, window=window),
                                  repeats)
            ds = upscale(path, hg=hg, window=window)
            write_s, _ = median_time(lambda ds=ds: write_profiles(ds, Path(tmp) / "p.h5"), repeats)
            total = wall + write_s
            out.append({
                "scene": "upscale",
                "label": label if not quick else label.replace("150", str(snapshots)),
                "cells": CELLS,
                "particles": 186,
                "threads": 1,
                "snapshots": snapshots,
                "output_heights": int(ds.sizes["y"]),
                "ms_per_step": 1e3 * total / snapshots,
                "wall_s": total,
                "target_s": TARGET_S,
                "meets_target": bool(total <= TARGET_S),
                "breakdown": {"upscale_s": wall, "write_profiles_s": write_s,
                              "generate_run_file_s (not counted)": generate_s},
            })
    return out
