"""``bedload validate``: list, run and report the validation cases."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from bedload.errors import BedloadError
from bedload.progress import Progress
from bedload.validation import all_cases, run_case, write_records
from bedload.validation.report import write_report


def main(args: argparse.Namespace) -> int:
    cases = all_cases()
    if args.list:
        for name in cases:
            print(name)
        return 0
    if args.report and not args.cases:
        for path in write_report():
            print(f"wrote {path}")
        return 0
    names = args.cases or list(cases)
    all_records = []
    failed = []
    unknown = [n for n in names if n not in cases]
    if unknown:
        raise BedloadError(f"unknown validation case {unknown[0]!r}; `bedload validate --list` "
                           "lists them")
    progress = Progress("validate", 0, len(names), unit="case", interval=0.0, label="cases done")
    for done, name in enumerate(names):
        if done:  # the cases done so far, the time they took, the ETA of the rest
            progress.update(done)
        records = run_case(name, quick=args.quick)
        if not args.quick:
            # docs/ holds the full forms only; quick records go to --json if asked for.
            write_records(name, records)
        all_records.extend(records)
        bad = [r for r in records if not r.passed]
        status = "PASS" if not bad else f"FAIL ({len(bad)} of {len(records)})"
        print(f"{name}: {status}")
        for r in records:
            mark = "ok " if r.passed else "BAD"
            print(f"  {mark} {r.quantity}: {r.value:.6g} vs {r.reference} (tol {r.tolerance})")
        if bad:
            failed.append(name)
    if args.json:
        Path(args.json).write_text(json.dumps([r.to_json() for r in all_records], indent=1) + "\n")
    if args.report:
        write_report()
    print(f"{len(names) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0
