"""Which Dask cluster a sweep runs on: a ``LocalCluster`` (the default), a running scheduler by
address, or SLURM/PBS jobs through dask-jobqueue (imported only when asked for).

A *case slot* is a worker that runs one case at a time with all its threads: every worker this
module starts offers the abstract resource ``CASE_RESOURCE`` once and every case task asks for
it, so Dask's own scheduling keeps one case per worker (no pool of our own). Workers of a
scheduler given by address offer it only if they were started with ``--resources case=1``;
where none does, each of their threads is a slot and runs its case on one numba thread.

Batch jobs end at their wall time. A job's worker retires itself a few minutes before
(``--lifetime``), the adaptive cluster submits a new job, and the case that was running there
is run again from its last checkpoint (``bedload.sweep.tasks``): a job's end costs at most one
checkpoint interval of the case.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from bedload.errors import BedloadError

CASE_RESOURCE = "case"

JOB_CLUSTERS = {"slurm": "SLURMCluster", "pbs": "PBSCluster"}
"""``--cluster`` choices: the dask-jobqueue cluster class of each."""

DEFAULT_JOB_MEMORY = "8GB"
"""Memory of a job when neither ``--memory`` nor dask-jobqueue's config gives it: a d/Δx = 10
case holds about 0.3 M cells (some 60 MB of fields) and its upscaling a snapshot at a time, so
this leaves room for numba, the worker and the profiles with a wide margin."""

CONNECT_TIMEOUT_S = 10.0
"""How long ``--scheduler`` waits for the scheduler to answer."""

LIFETIME_MARGIN_S = 300.0
"""A job's worker retires this long before the job's wall time, so that the batch system never
kills it in the middle of a checkpoint."""


@dataclass(frozen=True)
class EngineOptions:
    """The engine options of ``bedload sweep``; ``processes`` False (tests, notebooks) runs a
    local cluster's workers as threads of this process."""

    workers: int | None = None
    threads_per_worker: int | None = None
    scheduler: str | None = None
    cluster: str | None = None
    cores: int | None = None
    memory: str | None = None
    walltime: str | None = None
    processes: bool = True
    dashboard_address: str | None = ":8787"


@dataclass
class Engine:
    """An open engine: its client, a line saying what it is, and the resources a case asks for
    (None where no worker offers ``CASE_RESOURCE``)."""

    client: Any
    description: str
    resources: dict[str, float] | None

    def dashboard_line(self) -> str:
        """Where the Dask dashboard is, for the user (and whether it can be served)."""
        try:
            link = self.client.dashboard_link
        except (AttributeError, KeyError):  # a scheduler started without its dashboard
            return "Dask dashboard: none (the scheduler serves no dashboard)"
        local = self.client.cluster is not None
        if local and importlib.util.find_spec("bokeh") is None:
            return f"Dask dashboard: {link} (not served: install bokeh to see it)"
        return f"Dask dashboard: {link}"


def available_cores() -> int:
    """Cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def local_shape(options: EngineOptions, configured_threads: int, cases: int) -> tuple[int, int]:
    """(workers, threads per worker) of a local cluster: the threads of ``--threads-per-worker``,
    else the configs' ``[run] threads``, else (0: every core) the cores shared among the
    workers; the workers of ``--workers``, else as many slots as the cores hold at that many
    threads, and no more than there are cases."""
    cores = available_cores()
    threads = options.threads_per_worker or configured_threads or max(1, cores // (options.workers or 1))
    workers = options.workers or max(1, min(cases, cores // threads))
    return workers, threads


def walltime_seconds(text: str) -> float:
    """Seconds of a batch wall time: ``MM``, ``MM:SS``, ``HH:MM:SS`` or ``D-HH:MM:SS``."""
    match = re.fullmatch(r"(?:(\d+)-)?(\d+)(?::(\d+))?(?::(\d+))?", text.strip())
    if match is None:
        raise BedloadError(f"--walltime {text!r}: expected HH:MM:SS (or D-HH:MM:SS)")
    days, *clock = match.groups()
    numbers = [int(v) for v in clock if v is not None]
    # SLURM's reading: one number is minutes, two are minutes:seconds, three h:min:s
    weights = {1: [60], 2: [60, 1], 3: [3600, 60, 1]}[len(numbers)]
    return 86400.0 * int(days or 0) + float(sum(w * n for w, n in zip(weights, numbers, strict=True)))


def job_cluster(options: EngineOptions, threads: int) -> Any:
    """The dask-jobqueue cluster of ``--cluster``: one worker a job with ``--cores`` threads
    (default ``threads``), one case slot each, retiring before the job's wall time."""
    kind = str(options.cluster)
    try:
        jobqueue = importlib.import_module("dask_jobqueue")
    except ImportError:
        raise BedloadError(f"--cluster {kind} needs dask-jobqueue: pip install 'bedload[cluster]'") from None
    import dask

    extra = ["--resources", f"{CASE_RESOURCE}=1"]
    kwargs: dict[str, Any] = {"cores": options.cores or threads, "processes": 1}
    if options.walltime is not None:
        lifetime = max(walltime_seconds(options.walltime) - LIFETIME_MARGIN_S, 60.0)
        extra += ["--lifetime", f"{lifetime:.0f}s"]
        kwargs["walltime"] = options.walltime
    kwargs["memory"] = (options.memory or dask.config.get(f"jobqueue.{kind}.memory", None)
                        or DEFAULT_JOB_MEMORY)
    try:
        return getattr(jobqueue, JOB_CLUSTERS[kind])(worker_extra_args=extra, **kwargs)
    except (ValueError, TypeError) as exc:
        raise BedloadError(f"--cluster {kind}: {exc}") from None


@contextmanager
def open_engine(options: EngineOptions, configured_threads: int, cases: int) -> Iterator[Engine]:
    """Connect to the engine the options name (module docstring); closes what it started."""
    from distributed import Client, LocalCluster

    if options.scheduler is not None:
        try:
            client = Client(options.scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, ValueError) as exc:
            raise BedloadError(f"--scheduler {options.scheduler}: no scheduler answers ({exc})") from None
        with client:
            yield _remote_engine(client, options.scheduler)
        return
    if options.cluster is not None:
        threads = options.threads_per_worker or configured_threads or 1
        jobs = min(options.workers or cases, cases)
        with job_cluster(options, threads) as cluster, Client(cluster) as client:
            cluster.adapt(minimum=jobs, maximum=jobs)
            yield Engine(client, f"{JOB_CLUSTERS[options.cluster]}: up to {jobs} jobs of "
                         f"{options.cores or threads} cores, one case each", {CASE_RESOURCE: 1})
        return
    workers, threads = local_shape(options, configured_threads, cases)
    with LocalCluster(n_workers=workers, threads_per_worker=threads, processes=options.processes,
                      resources={CASE_RESOURCE: 1}, dashboard_address=options.dashboard_address) as cluster, \
            Client(cluster) as client:
        kind = "processes" if options.processes else "threads"
        yield Engine(client, f"LocalCluster: {workers} worker {kind} of {threads} threads, one case "
                     "each", {CASE_RESOURCE: 1})


def _remote_engine(client: Any, address: str) -> Engine:
    """A running scheduler's engine, once it has a worker: cases ask for ``CASE_RESOURCE`` if
    a worker offers it."""
    client.wait_for_workers(1)
    workers = client.scheduler_info(n_workers=-1)["workers"].values()
    slots = any(w.get("resources", {}).get(CASE_RESOURCE) for w in workers)
    threads = sum(int(w.get("nthreads", 1)) for w in workers)
    if slots:
        return Engine(client, f"scheduler {address}: workers with the resource {CASE_RESOURCE}, "
                      "one case each", {CASE_RESOURCE: 1})
    return Engine(client, f"scheduler {address}: {threads} worker threads, one case each on one "
                  f"numba thread (start workers with --resources {CASE_RESOURCE}=1 to give a case "
                  "a whole worker)", None)
