"""``bedload bench``: run benchmark scenes and write their JSON results."""

from __future__ import annotations

import argparse

from bedload.bench import run_bench
from bedload.bench.report import write_report


def main(args: argparse.Namespace) -> int:
    if args.report and not args.scenes:
        print(f"wrote {write_report()}")
        return 0
    result = run_bench(args.scenes or None, json_path=args.json, quick=args.quick)
    for entry in result["scenes"]:
        keys = ("ms_per_step", "ms_per_step_median", "ratio_to_best", "us_per_step", "ns_per_cell_step", "ns_per_particle_step",
                "wall_s_per_time_unit", "forward_ms", "inverse_ms")
        numbers = ", ".join(f"{k} = {entry[k]:.4g}" for k in keys if k in entry)
        label = entry.get("label", "")
        print(f"{entry['scene']} {label} (threads {entry.get('threads', '?')}): {numbers}")
    if args.report:
        write_report()
    return 0
