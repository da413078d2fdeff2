"""One case of a sweep: run (or resume) → upscale at h_g = d → per-case fits; idempotent.

``run_case_task(spec)`` is what a Dask worker executes for a case:

1. a case already done returns at once (``skipped``): its marker ``<runs>/<name>.sweep.json``
   holds the hash of the effective config and of the analysis protocol (``config_digest``),
   and every output the marker names exists;
2. the run goes to ``t_end`` through ``bedload.reproduction.pipeline.run_case``, which resumes
   from ``<runs>/<name>.chk.h5`` when an earlier attempt left one (a retried task, a restarted
   sweep) and appends the sitting's wall time to ``<runs>/<name>.sittings.json``; a checkpoint
   whose physics differs from the config is refused, as ``bedload run --resume`` refuses it;
3. the run is upscaled at h_g = d over the averaging window (``averaging_window``) and the laws
   of one case are fitted (``pipeline.upscale_all``, ``pipeline.fit``);
4. the marker is written last, so a task stopped anywhere before it is simply done again.

A case that failed leaves ``<runs>/<name>.failed.json`` with its reason and config digest: a
later sweep reports it failed without running it again, as a deterministic run would fail the
same way, unless told to (``--retry-failed``, after a change of code); a success removes it.

A ``BedloadError`` (a bad config, a run that went unstable, an input that cannot be read) is
the case's failure: returned with its one-line reason, not raised, because a retry would fail
the same way. Anything else (a lost worker, an interrupted process) propagates, and Dask
retries the task (``retries=``), which resumes from the last checkpoint.

Inside a worker the task reports its state and its run's progress lines as events on the
sweep's topic (``distributed.Worker.log_event``), which the command's table reads.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bedload.config import Config, config_values, load_config
from bedload.errors import BedloadError
from bedload.reproduction.pipeline import Paths, fit, run_case, simulated_end, upscale_all
from bedload.resume import resume_changes
from bedload.rheology.command import FitSettings
from bedload.sweep.engine import CASE_RESOURCE

EVENT_TOPIC = "bedload-sweep"

SWEEP_HG = 1.0
"""h_g of the per-case fits, in d: the paper fits its laws to the h_g = d profiles (Sec. IV)."""

PAPER_WINDOW = (550.0, 1300.0)
"""The paper's averaging window, in 1/Γ̇ (Sec. II C: 150 snapshots over [550, 1300])."""

PAPER_SAMPLES = 150

IGNORED_KEYS = frozenset({"scene.description", "run.output", "run.threads"})
"""Config keys left out of a case's hash: they change neither the run's bits (the kernels give
the same bits for any thread count) nor its analysis; the output's place is the runs folder,
where the marker lives too."""

MARKER_FORMAT = "bedload-sweep-case"
FAILURE_FORMAT = "bedload-sweep-failure"


@dataclass(frozen=True)
class CaseSpec:
    """A case of a sweep: its config, where its files go and the sweep's overrides."""

    name: str
    """File stem of the case's outputs: ``<config stem>_dx<cells per d>``."""
    config_path: str
    runs: str
    resolution: int | None = None
    """``grid.cells_per_d`` instead of the config's (``--resolution``)."""
    t_end: float | None = None
    """``run.t_end`` instead of the config's (``--t-end``)."""

    @property
    def paths(self) -> Paths:
        return Paths(Path(self.runs), self.name)

    @property
    def marker(self) -> Path:
        return Path(self.runs) / f"{self.name}.sweep.json"

    @property
    def failure(self) -> Path:
        """Where the case's last failure is kept (module docstring)."""
        return Path(self.runs) / f"{self.name}.failed.json"

    def config(self, threads: int | None = None) -> Config:
        """The effective config: the sweep's overrides, outputs in the runs folder, and
        ``threads`` numba threads (None: the config's own)."""
        return _overridden(load_config(self.config_path), self.runs, self.name, self.resolution,
                           self.t_end, threads)


def case_spec(config_path: str | Path, runs: str | Path, resolution: int | None = None,
              t_end: float | None = None) -> CaseSpec:
    """The spec of the case of ``config_path``, named after its file and its resolution (so
    that the d/Δx = 5 and 10 runs of a case share a runs folder), with absolute paths (the
    workers share the file system); ``ConfigError`` if the config, or the config with the
    overrides, is not valid."""
    config = _overridden(load_config(config_path), str(runs), "probe", resolution, t_end, None)
    stem = Path(config_path).stem
    name = f"{stem}_dx{config['grid']['cells_per_d']:g}" if "grid" in config.sections else stem
    # absolute: a worker of another machine (or folder) reads and writes the same files
    return CaseSpec(name, str(Path(config_path).resolve()), str(Path(runs).resolve()), resolution, t_end)


def _overridden(config: Config, runs: str, name: str, resolution: int | None, t_end: float | None,
                threads: int | None) -> Config:
    run: dict[str, Any] = {"output": str(Path(runs) / f"{name}.h5")}
    if t_end is not None:
        run["t_end"] = float(t_end)
    if threads is not None:
        run["threads"] = int(threads)
    changes: dict[str, dict[str, Any]] = {"run": run}
    if resolution is not None:
        changes["grid"] = {"cells_per_d": int(resolution)}
    return config.replace(**changes)


def averaging_window(t_end: float) -> tuple[float, float]:
    """The paper's window [550, t_end] (Sec. II C); a protocol shortened below t = 1300/Γ̇
    (``--t-end``) averages over the same share of its run, from 550/1300 of t_end on."""
    t0 = min(PAPER_WINDOW[0], t_end * PAPER_WINDOW[0] / PAPER_WINDOW[1])
    return t0, t_end


def protocol(config: Config) -> dict[str, Any]:
    """What is done with a case's run: h_g, window, snapshots averaged, fit windows."""
    return {"hg": SWEEP_HG, "window": list(averaging_window(float(config["run"]["t_end"]))),
            "samples": PAPER_SAMPLES, "fits": dataclasses.asdict(FitSettings(keep_going=True))}


def config_digest(config: Config) -> str:
    """SHA-256 of the effective config's values (``IGNORED_KEYS`` left out) and the protocol."""
    values = {k: v for k, v in config_values(config).items() if k not in IGNORED_KEYS}
    text = json.dumps({"config": values, "protocol": protocol(config)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _kept(path: Path, fmt: str, digest: str) -> dict[str, Any] | None:
    """The JSON file at ``path`` if it is of format ``fmt`` and holds this config digest."""
    try:
        kept = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if kept.get("format") != fmt or kept.get("config_hash") != digest:
        return None
    return kept


def finished(spec: CaseSpec, digest: str) -> dict[str, Any] | None:
    """The case's marker if the case is done with this config digest and its outputs exist."""
    marker = _kept(spec.marker, MARKER_FORMAT, digest)
    if marker is None or not all(Path(p).exists() for p in marker.get("outputs", {}).values()):
        return None
    return marker


def failed_before(spec: CaseSpec, digest: str) -> dict[str, Any] | None:
    """The case's kept failure if it failed with this config digest (module docstring)."""
    return _kept(spec.failure, FAILURE_FORMAT, digest)


def _keep_failure(spec: CaseSpec, reason: str) -> None:
    try:
        digest = config_digest(spec.config())
    except BedloadError:  # a config that does not load fails again at once: nothing to keep
        return
    spec.failure.write_text(json.dumps({
        "format": FAILURE_FORMAT, "case": spec.name, "config": spec.config_path,
        "config_hash": digest, "reason": reason, "failed": time.strftime("%Y-%m-%d %H:%M:%S"),
    }, indent=1) + "\n")


def run_case_task(spec: CaseSpec, topic: str = EVENT_TOPIC) -> dict[str, Any]:
    """Run, upscale and fit one case (module docstring), reporting on the event ``topic``;
    returns its outcome: the marker's entries with ``state`` ``done`` or ``skipped``, or
    ``state`` ``failed`` with ``reason`` (then kept in ``spec.failure``)."""
    reporter = Reporter(spec.name, topic)
    try:
        with reporter.forwarding_progress():
            return _run_case(spec, reporter)
    except BedloadError as exc:
        reporter.state("failed", reason=str(exc))
        _keep_failure(spec, str(exc))
        return {"case": spec.name, "config": spec.config_path, "state": "failed", "reason": str(exc)}


def _run_case(spec: CaseSpec, reporter: Reporter) -> dict[str, Any]:
    config = spec.config(reporter.case_threads())
    digest = config_digest(config)
    done = finished(spec, digest)
    if done is not None:
        reporter.state("skipped", t=done["t_reached"], t_end=done["t_end"])
        return {**done, "state": "skipped"}
    paths = spec.paths
    if paths.checkpoint.exists():
        resume_changes(config, spec.config_path, paths.checkpoint, hint=(
            f"move {paths.run} and {paths.checkpoint} away to run the case afresh"))
    t_end = float(config["run"]["t_end"])
    reporter.state("running", t_end=t_end)
    run_case(config, paths)
    settings = protocol(config)
    reporter.state("upscaling", t=t_end, t_end=t_end)
    profiles = upscale_all(paths, (SWEEP_HG,), tuple(settings["window"]), settings["samples"])
    reporter.state("fitting", t=t_end, t_end=t_end)
    fits = fit(profiles[SWEEP_HG], paths.fits)
    marker = {
        "format": MARKER_FORMAT, "case": spec.name, "config": spec.config_path,
        "config_hash": digest, "protocol": settings, "t_end": t_end,
        "t_reached": simulated_end(paths.run),
        "outputs": {"run": str(paths.run), "sittings": str(paths.sittings),
                    "profiles": str(profiles[SWEEP_HG]), "fits": str(paths.fits)},
        "fit_errors": fits["errors"], "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    tmp = spec.marker.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(marker, indent=1) + "\n")
    tmp.replace(spec.marker)
    spec.failure.unlink(missing_ok=True)
    reporter.state("done", t=marker["t_reached"], t_end=t_end, fits_not_made=len(fits["errors"]))
    return {**marker, "state": "done"}


class Reporter:
    """A task's events: its state changes and its progress lines, on ``topic`` (the sweep's own
    topic, ``EVENT_TOPIC`` and a suffix); nothing outside a Dask worker (the task called
    directly from Python)."""

    def __init__(self, case: str, topic: str = EVENT_TOPIC):
        self.case, self.topic = case, topic
        from distributed import get_worker

        try:
            self.worker: Any = get_worker()
        except ValueError:
            self.worker = None

    def case_threads(self) -> int | None:
        """numba threads of a case here: every thread of a worker that is one case slot (it
        offers the resource ``CASE_RESOURCE``), one where each of the worker's threads runs a
        case, and the config's own outside a worker."""
        if self.worker is None:
            return None
        if self.worker.state.total_resources.get(CASE_RESOURCE):
            return int(self.worker.state.nthreads)
        return 1

    def state(self, state: str, **fields: Any) -> None:
        self.emit({"state": state, **fields})

    def emit(self, message: dict[str, Any]) -> None:
        if self.worker is not None:
            self.worker.log_event(self.topic, {"case": self.case, **message})

    @contextmanager
    def forwarding_progress(self) -> Iterator[None]:
        """Forward this thread's ``bedload.progress`` records (the progress lines of the run and
        of its initialisation's phases) as events while the context lasts."""
        logger = logging.getLogger("bedload.progress")
        handler = _ProgressForwarder(self, threading.get_ident())
        level = logger.level
        if not logger.isEnabledFor(logging.INFO):  # a worker process configures no bedload logging
            logger.setLevel(logging.INFO)
        logger.addHandler(handler)
        try:
            yield
        finally:
            logger.removeHandler(handler)
            logger.setLevel(level)


class _ProgressForwarder(logging.Handler):
    def __init__(self, reporter: Reporter, thread: int):
        super().__init__()
        self.reporter, self.thread = reporter, thread

    def emit(self, record: logging.LogRecord) -> None:
        numbers = getattr(record, "progress", None)
        if numbers is None or record.thread != self.thread:  # another case's thread: not ours
            return
        message = {"phase": numbers["phase"]}
        if numbers["phase"] == "run":  # the initialisation's phases count their own time
            message.update(t=numbers["time"], t_end=numbers["end"], rate=numbers["rate"])
        self.reporter.emit(message)
