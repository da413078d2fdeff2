"""``bedload reproduce [CASE] [--quick] [--runs DIR] [--no-run] [--report]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from bedload.cli import wall_duration
from bedload.errors import BedloadError
from bedload.reproduction.cases import CASES, repository_root
from bedload.reproduction.pipeline import reproduce
from bedload.reproduction.report import write_report
from bedload.validation import write_records


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Run a reproduction case of the paper end to end: the simulation (resumed from its "
        "checkpoint when an earlier sitting left one), upscaling at h_g = d, d/2, d/4, d/10, the "
        "fits, the records compared with the paper's values, the figures and docs/reproduction.md."
    )
    parser.add_argument("case", nargs="?", default=next(iter(CASES)), choices=sorted(CASES),
                        metavar="CASE", help=f"reproduction case (default and choices: "
                        f"{', '.join(sorted(CASES))})")
    parser.add_argument("--quick", action="store_true",
                        help="the minutes-long form on a small box (checks the chain, not the "
                        "physics; writes nothing under docs/)")
    parser.add_argument("--runs", metavar="DIR", default="runs/reproduction",
                        help="folder for run, checkpoint and profiles files (default: "
                        "runs/reproduction; keep it outside the repository)")
    parser.add_argument("--no-run", action="store_true",
                        help="do not run: upscale and fit the run file as it is (a run still "
                        "going on is averaged over the part of the window it has reached)")
    parser.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"), default=None,
                        help="average over [T0, T1] instead of the case's window (an interim "
                        "look at a run that has not reached the window yet; the page says so)")
    parser.add_argument("--wall-limit", metavar="DURATION", default=None, type=wall_duration,
                        help="stop the run with a checkpoint before this much wall time (e.g. "
                        "2h); run the command again to go on")
    parser.add_argument("--report", action="store_true",
                        help="only rebuild docs/reproduction.md from the records and summaries")


def main(args: argparse.Namespace) -> int:
    if args.report:
        print(f"wrote {write_report()}")
        return 0
    case = CASES[args.case]
    docs = None if args.quick else repository_root() / "docs" / "reproduction"
    runs = Path(args.runs)
    if runs.exists() and not runs.is_dir():
        raise BedloadError(f"--runs {runs}: not a folder")
    records, summary = reproduce(case, args.quick, runs, docs, run=not args.no_run,
                                 window=tuple(args.window) if args.window else None,
                                 wall_limit_s=args.wall_limit)
    if summary.get("stopped_at_wall_limit"):
        print(f"{case.validation_name}: stopped at the wall limit; run the same command to go on")
        return 0
    for r in records:
        mark = "ok " if r.passed else "BAD"
        print(f"  {mark} {r.quantity}: {r.value:.4g} vs {r.reference} (tol {r.tolerance})")
    if not args.quick:
        print(f"wrote {write_records(case.validation_name, records)}")
        print(f"wrote {write_report()}")
    bad = sum(not r.passed for r in records)
    print(f"{case.validation_name} ({summary['form']}): {len(records) - bad} passed, {bad} failed")
    return 0
