"""``bedload sweep CONFIG_DIR [--resolution N] [--t-end T] [--only GLOB] [--runs DIR] [engine]``.

Every ``*.toml`` of CONFIG_DIR (those whose name matches ``--only``) is a case and one Dask task
(``bedload.sweep.tasks``): run, resumed from its checkpoint; upscale at h_g = d; the per-case
fits. Cases already done are skipped, a failed case is reported with its reason while the
others go on. While the tasks run, a summary table (case, state, simulated time, ETA) is
redrawn in place on a terminal and written as log lines otherwise. At the end the sweep record
(``bedload.sweep.results``) is written to ``<runs>/sweep.json``; ``bedload sweep --report``
writes its section of docs/sweep.md and its figures (``docs/sweep/``, Figs. 8, 11, 13, 14, 16).
"""

from __future__ import annotations

import argparse
import fnmatch
import logging
import math
import sys
import time
import uuid
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TextIO

from bedload.errors import BedloadError
from bedload.progress import format_duration
from bedload.reproduction.cases import repository_root
from bedload.sweep import plan
from bedload.sweep.engine import JOB_CLUSTERS, EngineOptions, open_engine
from bedload.sweep.results import (
    RECORD_NAME,
    build_record,
    draw_figures,
    read_record,
    write_record,
    write_section,
)
from bedload.sweep.tasks import (
    EVENT_TOPIC,
    CaseSpec,
    case_spec,
    config_digest,
    failed_before,
    finished,
    run_case_task,
)

LOGGER = logging.getLogger("bedload.sweep")

REFRESH_S = 0.5
"""How often the table looks for news from the workers."""

FIGURES_FOLDER = "sweep"
"""Folder of the figures of ``--report``, beside docs/sweep.md."""


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: must be at least 1")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"{text!r}: must be positive")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Run every case config of a folder (e.g. configs/table1, the 16 cases of Table I) on a "
        "Dask cluster: each case is run (resumed from its checkpoint), upscaled at h_g = d and "
        "fitted; finished cases are skipped; the cross-case fits go to <runs>/sweep.json "
        "(docs/sweep.md).")
    parser.add_argument("config_dir", nargs="?", metavar="CONFIG_DIR", help="folder of case configs")
    parser.add_argument("--resolution", type=_positive_int, metavar="N",
                        help="grid cells per diameter instead of each config's (5 or 10: the "
                        "reduced and the paper's resolution)")
    parser.add_argument("--t-end", type=_positive_float, metavar="T",
                        help="run to t = T (1/Γ̇) instead of each config's t_end; the averaging "
                        "window keeps the paper's share of the run (docs/sweep.md)")
    parser.add_argument("--only", metavar="GLOB", nargs="+",
                        help="only the configs whose name matches one of these, e.g. 'rep1_*' "
                             "'rep0.1_theta0.67'")
    parser.add_argument("--runs", metavar="DIR", default="runs/sweep",
                        help="folder of the run, checkpoint, profiles, fits and record files "
                        "(default: runs/sweep)")
    parser.add_argument("--retry-failed", action="store_true",
                        help="run again the cases that failed before with the same config (by "
                        "default they are reported failed without running: a run fails the same "
                        "way until the code changes)")
    parser.add_argument("--retries", type=int, default=2, metavar="N",
                        help="times a case is run again after its worker was lost (it resumes "
                        "from its checkpoint; default 2)")
    parser.add_argument("--report", action="store_true",
                        help="only write the generated section of docs/sweep.md and its figures "
                        "(docs/sweep/) from <runs>/sweep.json")
    parser.add_argument("--plan", action="store_true",
                        help="run nothing: estimate each case's wall time at d/Δx = 5 and 10 (or "
                        "--resolution) and the sweep's on --nodes nodes, beside the reproduction "
                        "runs' measured rates; writes docs/sweep/plan.json and its section of "
                        "docs/sweep.md")
    parser.add_argument("--nodes", type=_positive_int, nargs="+", metavar="N",
                        help="node counts of --plan (default: 1 4 16)")
    engine = parser.add_argument_group("engine (default: a LocalCluster on this machine)")
    engine.add_argument("--workers", type=_positive_int, metavar="N",
                        help="case slots: workers (local) or batch jobs (--cluster) running one "
                        "case each (default: as many as the cores hold)")
    engine.add_argument("--threads-per-worker", type=_positive_int, metavar="N",
                        help="threads of each case (default: the configs' [run] threads, or the "
                        "cores shared among the workers)")
    engine.add_argument("--scheduler", metavar="ADDRESS",
                        help="use a running Dask scheduler, e.g. tcp://10.0.0.5:8786")
    engine.add_argument("--cluster", choices=sorted(JOB_CLUSTERS),
                        help="submit batch jobs through dask-jobqueue (pip install 'bedload[cluster]')")
    engine.add_argument("--cores", type=_positive_int, metavar="N", help="cores of each job (--cluster)")
    engine.add_argument("--memory", metavar="SIZE", help="memory of each job, e.g. 8GB (--cluster)")
    engine.add_argument("--walltime", metavar="HH:MM:SS", help="wall time of each job (--cluster)")


def engine_options(args: argparse.Namespace) -> EngineOptions:
    """The engine options of the command line; ``BedloadError`` for options that do not go
    together."""
    if args.scheduler and args.cluster:
        raise BedloadError("--scheduler and --cluster exclude each other")
    job_only = [f"--{n}" for n in ("cores", "memory", "walltime") if getattr(args, n) is not None]
    if job_only and not args.cluster:
        raise BedloadError(f"{', '.join(job_only)}: only with --cluster")
    if args.scheduler and (args.workers or args.threads_per_worker):
        raise BedloadError("--workers and --threads-per-worker set a cluster this command starts; "
                           "with --scheduler the running workers decide")
    return EngineOptions(args.workers, args.threads_per_worker, args.scheduler, args.cluster,
                         args.cores, args.memory, args.walltime)


def select_configs(folder: Path, only: list[str] | None) -> list[Path]:
    """The ``*.toml`` of ``folder`` whose name (with or without ``.toml``) matches one of the
    globs ``only``."""
    if not folder.is_dir():
        raise BedloadError(f"{folder}: no such folder of case configs")
    configs = sorted(folder.glob("*.toml"))
    if only is not None:
        configs = [p for p in configs
                   if any(fnmatch.fnmatch(p.stem, g) or fnmatch.fnmatch(p.name, g) for g in only)]
    if not configs:
        matching = f" matching --only {' '.join(repr(g) for g in only)}" if only is not None else ""
        raise BedloadError(f"{folder}: no *.toml case configs{matching}")
    return configs


class SummaryTable:
    """The state of every case: redrawn in place on a terminal, one log line per change
    otherwise (``bedload.progress``'s rule)."""

    HEADERS = ("case", "state", "t (1/Γ̇)", "ETA")

    def __init__(self, names: Sequence[str], stream: TextIO = sys.stderr):
        self.rows: dict[str, dict[str, Any]] = {n: {"state": "queued"} for n in names}
        self.stream = stream
        self.in_place = stream.isatty()
        self._drawn = 0

    def update(self, case: str, message: dict[str, Any]) -> None:
        """Take a task's event (or outcome); off a terminal, log the row if it changed."""
        row = self.rows[case]
        before = self.cells(case)
        row.update({k: v for k, v in message.items() if k != "case"})
        if message.get("state") not in (None, "running"):
            row.pop("phase", None)
        if not self.in_place and self.cells(case) != before:
            _, state, t, eta = self.cells(case)
            LOGGER.info(f"{case}: {state}, t = {t}, ETA {eta}")

    def cells(self, case: str) -> tuple[str, str, str, str]:
        row = self.rows[case]
        state = row["state"]
        if state == "failed":
            state = f"failed: {row.get('reason')}"
        elif state == "running" and row.get("phase") not in (None, "run"):
            state = f"running ({row['phase']})"
        elif state in ("done", "skipped") and row.get("fits_not_made"):
            state = f"{state} ({row['fits_not_made']} fits not made)"
        t, t_end, rate = row.get("t"), row.get("t_end"), row.get("rate")
        time_text = f"{t:.4g}/{t_end:.4g}" if t is not None and t_end is not None else "-"
        eta = "-"
        if state == "running" and t is not None and rate is not None and math.isfinite(rate):
            eta = format_duration(max(t_end - t, 0.0) * rate)
        return case, state, time_text, eta

    def lines(self) -> list[str]:
        table = [self.HEADERS, *(self.cells(c) for c in self.rows)]
        widths = [max(len(r[i]) for r in table) for i in range(len(self.HEADERS))]
        return ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip() for r in table]

    def draw(self) -> None:
        """Redraw the table over its previous drawing (terminal only)."""
        if not self.in_place:
            return
        up = f"\x1b[{self._drawn}F\x1b[J" if self._drawn else ""
        lines = self.lines()
        self.stream.write(up + "\n".join(lines) + "\n")
        self.stream.flush()
        self._drawn = len(lines)


def failed(case: str, config: str, reason: str) -> dict[str, Any]:
    """The outcome of a case that failed outside its task (a config that does not load, a lost
    worker once its retries are spent), its reason on one line."""
    return {"case": case, "config": config, "state": "failed", "reason": " ".join(reason.split())}


def sweep(specs: Sequence[CaseSpec], options: EngineOptions, retries: int = 2,
          task: Callable[[CaseSpec, str], dict[str, Any]] = run_case_task,
          table: SummaryTable | None = None, retry_failed: bool = False) -> list[dict[str, Any]]:
    """Run the cases not done yet as Dask tasks of ``task`` on the engine of ``options``; the
    outcome of every case, in the order of ``specs``. A case that failed before with the same
    config is reported failed again without running, unless ``retry_failed``."""
    table = table or SummaryTable([s.name for s in specs])
    outcomes: dict[str, dict[str, Any]] = {}
    pending = []
    for spec in specs:
        digest = config_digest(spec.config())
        done = finished(spec, digest)
        before = None if retry_failed or done is not None else failed_before(spec, digest)
        if before is not None:
            outcomes[spec.name] = failed(spec.name, spec.config_path, (
                f"{before['reason']} (its attempt of {before['failed']}; --retry-failed runs it "
                "again)"))
            table.update(spec.name, {"state": "failed", "reason": outcomes[spec.name]["reason"]})
            continue
        if done is None:
            pending.append(spec)
            continue
        outcomes[spec.name] = {**done, "state": "skipped"}
        table.update(spec.name, {"state": "skipped", "t": done["t_reached"], "t_end": done["t_end"],
                                 "fits_not_made": len(done["fit_errors"])})
    if pending:
        configured = max(int(spec.config()["run"]["threads"]) for spec in pending)
        topic = f"{EVENT_TOPIC}-{uuid.uuid4().hex}"  # this sweep's events only, on a shared scheduler
        with open_engine(options, configured, len(pending)) as engine:
            print(engine.description, flush=True)
            print(engine.dashboard_line(), flush=True)
            futures = {engine.client.submit(task, spec, topic, key=f"bedload-sweep-{spec.name}-{topic[-8:]}",
                                            retries=retries, resources=engine.resources, pure=False): spec
                       for spec in pending}
            seen = 0
            while futures:
                table.draw()
                time.sleep(REFRESH_S)
                events = engine.client.get_events(topic)
                for _, message in events[seen:]:
                    table.update(message["case"], message)
                seen = len(events)
                for future in [f for f in futures if f.done()]:
                    spec = futures.pop(future)
                    try:
                        outcome = future.result()
                    except Exception as exc:  # the task's own error or a lost worker, retries spent
                        outcome = failed(spec.name, spec.config_path, f"{type(exc).__name__}: {exc}")
                    outcomes[spec.name] = outcome
                    table.update(spec.name, {k: outcome[k] for k in ("state", "reason") if k in outcome})
            table.draw()
    return [outcomes[s.name] for s in specs]


def plan_main(args: argparse.Namespace) -> int:
    """``bedload sweep CONFIG_DIR --plan``: the plan record and its docs section."""
    configs = select_configs(Path(args.config_dir), args.only)
    docs = repository_root() / "docs"
    record = plan.build_plan(
        configs, resolutions=(args.resolution,) if args.resolution else plan.DEFAULT_RESOLUTIONS,
        nodes=tuple(args.nodes or plan.DEFAULT_NODES),
        summaries=sorted((docs / "reproduction").glob("*.json")))
    target = docs / FIGURES_FOLDER / "plan.json"
    plan.write_plan(record, target, docs / "sweep.md")
    print(plan.markdown_section(record))
    print(f"wrote {target} and its section of {docs / 'sweep.md'}")
    return 0


def main(args: argparse.Namespace) -> int:
    runs = Path(args.runs)
    if runs.exists() and not runs.is_dir():
        raise BedloadError(f"--runs {runs}: not a folder")
    if args.report:
        record = read_record(runs / RECORD_NAME)
        page = repository_root() / "docs" / "sweep.md"
        try:
            figures = draw_figures(runs / RECORD_NAME, page.parent / FIGURES_FOLDER)
        except BedloadError as exc:
            LOGGER.warning(f"no figures: {exc}")
            figures = []
        for f in figures:
            print(f"wrote {f}")
        write_section(record, page, [f"{FIGURES_FOLDER}/{f.name}" for f in figures])
        print(f"wrote {page}")
        return 0
    if args.config_dir is None:
        raise BedloadError("bedload sweep: give CONFIG_DIR (or --report)")
    if args.plan:
        return plan_main(args)
    if args.retries < 0:
        raise BedloadError(f"--retries {args.retries}: must be 0 or more")
    options = engine_options(args)
    specs, early = [], []
    for path in select_configs(Path(args.config_dir), args.only):
        try:
            specs.append(case_spec(path, runs, args.resolution, args.t_end))
        except BedloadError as exc:
            early.append(failed(path.stem, str(path), str(exc)))
    runs.mkdir(parents=True, exist_ok=True)
    outcomes = sweep(specs, options, args.retries, retry_failed=args.retry_failed) if specs else []
    record = build_record([*outcomes, *early], runs=runs)
    target = write_record(runs, record)
    table = SummaryTable([c["case"] for c in record["cases"]])
    for c in record["cases"]:
        table.rows[c["case"]] = {**c, "t": c.get("t_reached"), "fits_not_made": len(c.get("fit_errors", []))}
    print("\n".join(table.lines()))
    bad = [c for c in record["cases"] if c["state"] == "failed"]
    print(f"wrote {target}: {len(record['cases']) - len(bad)} cases finished, {len(bad)} failed")
    return 1 if bad else 0
