"""Grid → Model → Simulation: the generic run loop shared by every scene kind.

A *model* owns the physical state (fluid fields, particles) and knows how to advance it by one
time step; a ``Simulation`` owns everything around that: stop criteria, time-step control,
callbacks on schedules (diagnostics, health checks), output writers, checkpoints and restart.
``bedload run cfg.toml`` is ``build_simulation(load_config(path)).run()``; notebooks use the same
calls.

Exact restart: the checkpoint holds the model's ``state()`` and the simulation's own counters
(time, iteration, next due time of every schedule), so N steps in one go equal N/2 steps,
checkpoint, restart, N/2 steps, bit for bit.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from bedload.errors import BedloadError, RunFileError, SimulationBlowup
from bedload.io.checkpoint import load_checkpoint, save_checkpoint
from bedload.progress import Progress
from bedload.thread_tuning import ThreadTuner

LOGGER = logging.getLogger(__name__)


class Model(Protocol):
    """What a simulation needs from the physics it advances."""

    time: float
    iteration: int

    def time_step(self, dt: float) -> None:
        """Advance the state by ``dt`` (and ``time``/``iteration`` with it)."""

    def stable_dt(self) -> float:
        """Largest time step allowed now by the model's own limits (CFL, viscous, DEM)."""

    def health(self) -> str | None:
        """``None`` while the state is sound; else one line saying what went wrong (NaN...)."""

    def state(self) -> dict[str, Any]:
        """Everything an exact restart needs, as a nested dict of arrays and scalars."""

    def load_state(self, state: dict[str, Any]) -> None:
        """Restore a state produced by ``state()``."""

    def diagnostics(self) -> dict[str, float]:
        """Scalars for the time series (kinetic energy, CFL, max divergence, ...)."""


@dataclass
class Schedule:
    """Fires every ``interval`` time units (or every ``every`` iterations), starting at ``start``.

    ``land``: the run's steps end on this schedule's times (``Simulation.next_dt``) instead of
    the schedule firing at the first step after each.
    """

    interval: float | None = None
    every: int | None = None
    start: float = 0.0
    next_time: float = 0.0
    land: bool = False

    def __post_init__(self) -> None:
        if (self.interval is None) == (self.every is None):
            raise ValueError("a Schedule needs exactly one of interval= or every=")
        if self.land and self.interval is None:
            raise ValueError("only an interval Schedule can land steps on its times")
        self.next_time = self.start

    def due(self, time: float, iteration: int, slack: float = 0.0) -> bool:
        """Due now; ``slack``: how far short of its time a step may end and still count (the
        round-off of a clock summed over many sub-steps, ``Simulation.slack``)."""
        if self.every is not None:
            return iteration % self.every == 0
        return time >= self.next_time - slack - 1e-12 * max(1.0, abs(time))

    def advance(self, time: float, slack: float = 0.0) -> None:
        if self.interval is not None:
            while self.next_time <= time + slack + 1e-12 * max(1.0, abs(time)):
                self.next_time += self.interval


class OutputWriter(Protocol):
    """An output the loop owns (``Simulation.add_writer``), e.g. one stream of a run file."""

    def write(self, simulation: Simulation) -> None:
        """Write what is due now (called on the writer's schedule)."""

    def flush(self, simulation: Simulation) -> None:
        """Make everything written so far durable: runs before every checkpoint, so that a
        checkpoint never gets ahead of the output."""

    def finalize(self, simulation: Simulation) -> None:
        """Close the output, keeping everything written: runs once after the loop however it
        ended (``stop_time``, ``max_iterations``, the wall limit, an exception)."""


@dataclass
class Callback:
    """A named action run on a schedule with the simulation as its argument."""

    name: str
    schedule: Schedule
    func: Callable[[Simulation], None]


COLLAPSED_DT_FRACTION = 1e-4
"""A stable step below this fraction of the largest step the run has taken stops it as a
blow-up: a grain or the flow moving 10⁴ times faster than it already did is an instability,
and left alone the adaptive step shrinks towards zero and the run never ends nor fails
(docs/decisions.md). Measured against the steps taken, not ``dt_max``: a start-up ramp begins
far below ``dt_max`` and grows."""


class Simulation:
    """Runs a model to ``stop_time`` with adaptive Δt, callbacks and checkpoints.

    Δt = min(dt_max, model.stable_dt()), reduced so that steps land exactly on ``stop_time``
    and on the times of every landing schedule (``Schedule.land``: snapshots, fields,
    checkpoints, kept checkpoints), by equal steps (``next_dt``).
    After every step the model's ``health()`` is asked; a bad state, or a stable step below
    ``COLLAPSED_DT_FRACTION`` of the largest step taken so far, raises ``SimulationBlowup`` naming the last good
    checkpoint, which is never overwritten by a bad state.
    """

    def __init__(
        self,
        model: Model,
        stop_time: float,
        dt_max: float,
        checkpoint_path: str | Path | None = None,
        checkpoint_interval: float | None = None,
        max_iterations: int | None = None,
        prepare: Callable[[], None] | None = None,
    ):
        self.model = model
        self._prepare = prepare
        self.stop_time = float(stop_time)
        self.dt_max = float(dt_max)
        self.max_iterations = max_iterations
        self.callbacks: list[Callback] = []
        self.writers: list[OutputWriter] = []
        """Output writers (``add_writer``): flushed before every checkpoint, finalised after
        the loop."""
        self.before_checkpoint: list[Callable[[Simulation], None]] = []
        """Run by ``write_checkpoint`` before it saves, after the writers' ``flush``."""
        self.checkpoint_path = Path(checkpoint_path) if checkpoint_path else None
        self.last_good_checkpoint: Path | None = None
        self.dt = math.nan
        self.largest_dt = 0.0
        """The largest stable step of this sitting (``next_dt``), the scale of a collapse."""
        self.show_progress = True
        """Report progress (``bedload.progress``) while running; the model may add its own
        fields through an optional ``progress_fields() -> dict``."""
        self.thread_tuner: ThreadTuner | None = None
        """Chooses the thread count from the step times while running (``[run] threads = 0``;
        ``bedload.thread_tuning``); None keeps the count fixed."""
        self.checkpoint_metadata: dict[str, Any] = {}
        """Root attributes every checkpoint gets (``bedload.build_simulation``: the scene kind
        and the config's values, which a resume compares with its own)."""
        self.config_changes: list[dict[str, Any]] = []
        """Config changes a resume was allowed to make (``bedload run --allow-config-change``);
        the run-file writer records them when it reopens the file."""
        self._kept_pending: list[float] = []
        """Times of kept checkpoints not written yet (``keep_checkpoints``)."""
        self.wall_limit_s: float | None = None
        """Stop, with a checkpoint, before this much wall time has passed in ``run`` (a batch
        system's limit; ``bedload run --wall-limit``); None: no limit."""
        self.stopped_at_wall_limit = False
        self.time_unit = "time unit"
        """Name of the scene's time unit in progress lines (e.g. ``1/Γ̇``)."""
        if self.checkpoint_path is not None and checkpoint_interval:
            self.add_callback(
                "checkpoint", Schedule(interval=checkpoint_interval, land=True),
                Simulation.write_checkpoint,
            )

    def add_callback(
        self, name: str, schedule: Schedule, func: Callable[[Simulation], None]
    ) -> None:
        if any(c.name == name for c in self.callbacks):
            raise ValueError(f"callback {name!r} added twice")
        self.callbacks.append(Callback(name, schedule, func))

    def add_writer(self, name: str, schedule: Schedule, writer: OutputWriter) -> None:
        """``writer.write`` as the callback ``name`` on ``schedule``; the loop also flushes the
        writer before every checkpoint and finalises it after ``run``."""
        self.add_callback(name, schedule, writer.write)
        self.writers.append(writer)

    def next_dt(self) -> float:
        """The next step: min(dt_max, stable Δt), then the interval up to the next landing time
        (``landing_times``) divided into the fewest equal steps no longer than that. The step
        count is that of full steps and one shortened step, but no step is a remnant: a
        shortened step changes a load that depends on Δt (the IBM forcing) at the very step
        an output records it (docs/decisions.md)."""
        dt = min(self.dt_max, self.model.stable_dt())
        if not dt >= COLLAPSED_DT_FRACTION * self.largest_dt:
            raise SimulationBlowup(
                f"time step collapsed to {dt:.3g} at t = {self.model.time:.6g}, below "
                f"{COLLAPSED_DT_FRACTION:g} of the run's largest step {self.largest_dt:.3g}: the "
                "model's stable step shrank without bound (an unstable coupling or contact)"
                f"{self._keep_note()}")
        self.largest_dt = max(self.largest_dt, dt)
        now = self.model.time
        tol = self.slack() + 1e-12 * max(1.0, abs(now))
        target = min([self.stop_time, *(t for t in self.landing_times() if t > now + tol)])
        remaining = target - now
        if remaining < dt * (1 + 1e-9):
            dt = remaining
        elif math.isfinite(remaining):
            dt = remaining / math.ceil(remaining / dt * (1 - 1e-9))
        if not (dt > 0 and math.isfinite(dt)):
            raise SimulationBlowup(
                f"time step collapsed to {dt!r} at t = {self.model.time:.6g}{self._keep_note()}"
            )
        return dt

    def landing_times(self) -> list[float]:
        """The next time of every landing schedule and the kept checkpoints still to write."""
        times = [cb.schedule.next_time for cb in self.callbacks if cb.schedule.land]
        return times + self._kept_pending

    def slack(self) -> float:
        """How far short of an output time a step may end and still land on it: a millionth of
        the step (a clock summed over thousands of DEM sub-steps, ``DemSystem.advance``, ends
        some 1e-11 off), and nothing before the first step."""
        return 1e-6 * self.dt if math.isfinite(self.dt) else 0.0

    def prepare(self) -> None:
        """Run the scene's initialisation (e.g. settling, a spin-up phase) if it has one and it has
        not run yet. ``run()`` calls it, except when it resumes from a checkpoint: the checkpoint
        already holds the initialised state, so a resumed run does not repeat the (long) phase."""
        if self._prepare is not None:
            prepare, self._prepare = self._prepare, None
            prepare()

    def run(self, resume: str | Path | None = None,
            start_from: Callable[[Simulation], None] | None = None) -> None:
        """Advance to ``stop_time``: continuing from the checkpoint ``resume`` if given, or from
        a state that ``start_from(simulation)`` loads into the model (another run's state, e.g.
        on a finer grid): then the initialisation is skipped, the clock goes on from that
        state's time, and the outputs are written for that state and then at the multiples of
        their intervals. Every writer is finalised when it returns or raises (a blow-up leaves
        a closed run file and the last good checkpoint)."""
        try:
            self._run(resume, start_from)
        finally:
            for writer in self.writers:
                writer.finalize(self)

    def _run(self, resume: str | Path | None,
             start_from: Callable[[Simulation], None] | None) -> None:
        began = time.perf_counter()
        if self.wall_limit_s is not None and self.checkpoint_path is None:
            raise BedloadError("a wall limit needs checkpoints to stop at: set [run] "
                               "checkpoint_interval > 0")
        if resume is not None:
            self._prepare = None
            self.restore(resume)
        elif start_from is not None:
            self._prepare = None
            start_from(self)
            for cb in self.callbacks:  # outputs of the starting state ...
                cb.schedule.next_time = self.model.time
            self._fire_callbacks()
            for cb in self.callbacks:  # ... then on the run's own grid of output times
                if cb.schedule.interval is not None:
                    cb.schedule.next_time = cb.schedule.start
                    cb.schedule.advance(self.model.time)
        else:
            self.prepare()
            self._fire_callbacks()
        progress = Progress("run", self.model.time, self.stop_time, unit=self.time_unit)
        while self.model.time < self.stop_time * (1 - 1e-12) - 1e-300:
            if self.max_iterations is not None and self.model.iteration >= self.max_iterations:
                break
            self.dt = self.next_dt()
            started = time.perf_counter()
            self.model.time_step(self.dt)
            if self.thread_tuner is not None:
                self.thread_tuner.step_done(time.perf_counter() - started)
            problem = self.model.health()
            if problem is not None:
                raise SimulationBlowup(
                    f"run stopped at t = {self.model.time:.6g} (step {self.model.iteration}): "
                    f"{problem}{self._keep_note()}"
                )
            self._fire_callbacks()
            if self.show_progress:
                progress.update(self.model.time, self._progress_fields)
            if self.wall_limit_s is not None and self._near_wall_limit(began, started):
                self._stop_at_wall_limit()
                break
        if self.show_progress:
            progress.update(self.model.time, self._progress_fields, force=True)

    def _near_wall_limit(self, began: float, step_started: float) -> bool:
        """True when another step and a checkpoint might not fit before the wall limit (the
        margin: three times the last step, and at least 30 s for the checkpoint)."""
        now = time.perf_counter()
        margin = max(3.0 * (now - step_started), 30.0)
        return now - began + margin >= float(self.wall_limit_s)

    def _stop_at_wall_limit(self) -> None:
        target = self.write_checkpoint()
        self.stopped_at_wall_limit = True
        LOGGER.info(f"wall limit: stopped at t = {self.model.time:.6g} (step "
                    f"{self.model.iteration}); resume with --resume {target}")

    def _progress_fields(self) -> dict[str, float]:
        fields = {"step": float(self.model.iteration), "Δt": self.dt}
        extra = getattr(self.model, "progress_fields", None)
        if extra is not None:
            fields.update(extra())
        return fields

    def _fire_callbacks(self) -> None:
        """Run the callbacks due now, the checkpoint last and every schedule advanced first, so
        a checkpoint holds a state in which this step's outputs are already written (a resumed
        run neither repeats nor skips them)."""
        t, it = self.model.time, self.model.iteration
        slack = self.slack()
        due = [cb for cb in self.callbacks if cb.schedule.due(t, it, slack)]
        for cb in due:
            cb.schedule.advance(t, slack)
        for cb in sorted(due, key=lambda c: c.name in ("checkpoint", "kept_checkpoint")):
            cb.func(self)

    def keep_checkpoints(self, times: list[float], path_for: Callable[[float], Path]) -> None:
        """Also write a checkpoint that is never overwritten at each of ``times`` (steps land on
        them), to ``path_for(time)`` (the state another run starts from, e.g. the d/Δx = 10
        reproduction from t = 550/Γ̇ of the d/Δx = 5 one). Times already passed when a run
        resumes are not written again."""
        pending = self._kept_pending
        pending[:] = sorted(float(t) for t in times)

        def keep(sim: Simulation) -> None:
            now = sim.model.time
            eps = sim.slack() + 1e-12 * max(1.0, abs(now))
            step = sim.dt if math.isfinite(sim.dt) else 0.0
            due = [t for t in pending if t <= now + eps]
            del pending[:len(due)]
            # reached during the last step (or now, at the start); earlier ones were passed
            # before this run resumed
            if due and (due[-1] > now - step + eps or step == 0.0):
                target = path_for(due[-1])
                sim.write_checkpoint(target)

        self.add_callback("kept_checkpoint", Schedule(every=1), keep)

    def _keep_note(self) -> str:
        if self.last_good_checkpoint is None:
            return "; no checkpoint had been written yet"
        return f"; last good checkpoint kept at {self.last_good_checkpoint}"

    def state(self) -> dict[str, Any]:
        """Model state plus the simulation's own counters."""
        return {
            "model": self.model.state(),
            "simulation": {
                "time": self.model.time,
                "iteration": self.model.iteration,
                "schedules": {c.name: c.schedule.next_time for c in self.callbacks},
            },
        }

    def write_checkpoint(self, path: str | Path | None = None) -> Path:
        target = Path(path) if path is not None else self.checkpoint_path
        if target is None:
            raise BedloadError("no checkpoint path configured")
        for writer in self.writers:
            writer.flush(self)
        for hook in self.before_checkpoint:
            hook(self)
        save_checkpoint(target, self.state(), self.checkpoint_metadata)
        self.last_good_checkpoint = target
        return target

    def restore(self, path: str | Path) -> None:
        state = load_checkpoint(path)
        try:
            self.model.load_state(state["model"])
            self.model.time = float(state["simulation"]["time"])
            self.model.iteration = int(state["simulation"]["iteration"])
        except (KeyError, IndexError, TypeError, ValueError) as exc:
            # a checkpoint of another scene (kind or size) lacks or misshapes this model's state
            raise RunFileError(
                f"{path}: checkpoint does not hold the state of this scene "
                f"({type(exc).__name__}: {exc})"
            ) from None
        for cb in self.callbacks:
            if cb.name in state["simulation"]["schedules"]:
                cb.schedule.next_time = float(state["simulation"]["schedules"][cb.name])
        self.last_good_checkpoint = Path(path)
