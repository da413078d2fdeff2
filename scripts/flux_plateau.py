"""Mean grain flux of run files over a window, with its 95 % interval.

    python scripts/flux_plateau.py T0 RUN.h5 [RUN.h5 ...] [--t1 T1]

For each run file: the median Δt over the window and q's mean with its interval
(``bedload.reproduction.pipeline.flux_plateau``: block means, Student's t), over
[T0, T1] (default: the run's last time). docs/notes/2026-12-21-hydro-virtual-mass.md quotes it.
"""

from __future__ import annotations

import argparse

import numpy as np

from bedload import open_run
from bedload.reproduction.pipeline import flux_plateau


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("t0", type=float)
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--t1", type=float, default=None)
    args = parser.parse_args()
    for path in args.runs:
        with open_run(path) as run:
            series = run.series
        t, q, dt = series["t"], series["q"], series["dt"]
        t1 = t[-1] if args.t1 is None else args.t1
        result = flux_plateau(t, q, (args.t0, t1))
        inside = (t >= args.t0) & (t <= t1)
        print(f"{path}: t {args.t0:g}-{t1:g}, dt median {np.median(dt[inside]):.4g}, "
              f"q {result['q_mean']:.4f} [{result['q_ci_low']:.4f}, {result['q_ci_high']:.4f}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
