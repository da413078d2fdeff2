"""``bedload ladder [CASE...] [--run] [--runs DIR] [--reproduction-runs DIR] [--sweep-runs DIR] [--report |
--experiments]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from bedload.cli import wall_duration
from bedload.errors import BedloadError
from bedload.ladder import experiments
from bedload.ladder.cases import CASES
from bedload.ladder.guide import SUMMARY_FILE
from bedload.ladder.pipeline import build_record, run_rung1, write_record
from bedload.ladder.report import write_report
from bedload.reproduction.cases import repository_root


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Measure the fidelity ladder of a case: rung 0 (continuum), rung 1 (unresolved "
        "Euler-Lagrange, run with --run) and the resolved runs of `bedload reproduce`, each "
        "against the finest resolved run; writes docs/ladder/<case>.json, the chart and "
        "docs/ladder.md."
    )
    parser.add_argument("cases", nargs="*", metavar="CASE",
                        help=f"ladder cases (default: all of {', '.join(CASES)})")
    parser.add_argument("--run", action="store_true",
                        help="run (or resume) rung 1 of each case first; without it a rung-1 run "
                        "that is not there or not finished is recorded as such")
    parser.add_argument("--runs", metavar="DIR", default="runs/ladder",
                        help="folder of the rung-1 run, sittings and profiles files (default: "
                        "runs/ladder; keep it outside the repository)")
    parser.add_argument("--reproduction-runs", metavar="DIR", default="runs/reproduction",
                        help="the runs folder of `bedload reproduce` (its --runs), where the "
                        "resolved runs' profiles and run files are (default: runs/reproduction)")
    parser.add_argument("--sweep-runs", metavar="DIR", default="runs/sweep",
                        help="the runs folder of `bedload sweep` (its --runs): a case without a "
                        "reproduction takes its sweep run as the resolved reference (default: "
                        "runs/sweep)")
    parser.add_argument("--wall-limit", metavar="DURATION", default=None, type=wall_duration,
                        help="stop a rung-1 run with a checkpoint before this much wall time")
    parser.add_argument("--report", action="store_true",
                        help="only rebuild docs/ladder.md, its figures and the summary `bedload "
                        "info` reads (src/bedload/data/ladder/summary.json) from the records")
    parser.add_argument("--experiments", action="store_true",
                        help="solve rung 0 for the laminar bedload experiments "
                        "(docs/ladder/experiments/experiments.json), then rebuild the page")


def main(args: argparse.Namespace) -> int:
    docs = repository_root() / "docs"
    if args.report or args.experiments:
        if args.cases or args.run or (args.report and args.experiments):
            raise BedloadError("--report (the page from the records) and --experiments (the "
                               "experiments' record, then the page) go alone: give no CASE, no "
                               "--run and not both")
        if args.experiments:
            print(f"wrote {experiments.write_record(experiments.build_record(), docs)}")
        print(f"wrote {write_report(docs, SUMMARY_FILE)} and {SUMMARY_FILE}")
        return 0
    unknown = [c for c in args.cases if c not in CASES]
    if unknown:
        raise BedloadError(f"unknown ladder case {unknown[0]!r}; known: {', '.join(CASES)}")
    runs, reproduction_runs = Path(args.runs), Path(args.reproduction_runs)
    sweep_runs = Path(args.sweep_runs)
    for folder, option in ((runs, "--runs"), (reproduction_runs, "--reproduction-runs"),
                           (sweep_runs, "--sweep-runs")):
        if folder.exists() and not folder.is_dir():
            raise BedloadError(f"{option} {folder}: not a folder")
    for name in args.cases or list(CASES):
        case = CASES[name]
        if args.run:
            sitting = run_rung1(case, runs, args.wall_limit)
            if sitting.get("stopped_at_wall_limit"):
                print(f"{name}: rung 1 stopped at the wall limit; run the same command to go on")
        print(f"wrote {write_record(build_record(case, runs, reproduction_runs, docs, sweep_runs), docs)}")
    print(f"wrote {write_report(docs, SUMMARY_FILE)} and {SUMMARY_FILE}")
    return 0
