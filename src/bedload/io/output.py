"""Run-file output of a simulation: series, snapshots and a final snapshot on schedules.

Shared by every scene kind whose model has the snapshot interface (DEM-only and coupled runs),
so that creating, resuming and closing a run file is written once. ``RunOutput`` is the file
and what goes into it; each of its streams is one of the loop's writers (``RunFileWriter``,
``bedload.simulation.OutputWriter``), so the loop flushes the file before every checkpoint and
closes it however the run ends.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from bedload.errors import ConfigError
from bedload.io.checkpoint import load_checkpoint
from bedload.io.fields import write_xdmf
from bedload.io.runfile import RunWriter, run_attributes
from bedload.simulation import Schedule, Simulation


class RunOutput:
    """The run file ``[run] output`` of ``model`` (see ``attach_run_output``): opened at the
    first write, closed once (``close``), after which flushing and closing do nothing (the
    final checkpoint comes after the final snapshot closed the file)."""

    def __init__(self, model: Any, config: Any, scales: dict[str, Any], geometry: dict[str, Any],
                 on_finish: Callable[[Simulation], None] | None = None):
        run = config["run"]
        self.model, self.config, self.scales, self.geometry = model, config, scales, geometry
        self.on_finish = on_finish
        self.path = run["output"]
        self.snapshot_layout = model.snapshot_layout()
        self.field_layout = None
        if run["fields_interval"] > 0:
            if not hasattr(model, "field_layout"):
                raise ConfigError(f"run.fields_interval = {run['fields_interval']:g}: scene kind "
                                  f"{config.kind!r} has no 3-D fields to write (set it to 0)")
            self.field_layout = model.field_layout()
        self._writer: RunWriter | None = None
        self._last_snapshot: float | None = None
        self.closed = False

    def writer(self, sim: Simulation) -> RunWriter:
        """The open file: a fresh run creates it, a resumed one (past its first step, with a
        checkpoint) reopens it at the checkpoint's time."""
        if self._writer is None:
            if sim.model.iteration > 0 and sim.last_good_checkpoint is not None:
                time = float(load_checkpoint(sim.last_good_checkpoint)["simulation"]["time"])
                self._writer = RunWriter.resume(self.path, time, config_changes=sim.config_changes)
            else:
                snapshots, ragged = self.snapshot_layout
                self._writer = RunWriter.create(
                    self.path, attrs=run_attributes(self.config),
                    scales=self.scales, geometry=self.geometry, derived=dict(self.config.derived),
                    static=self.model.static(), snapshots=snapshots, ragged=ragged,
                    fields=self.field_layout, series=self.model.SERIES,
                )
        return self._writer

    def series(self, sim: Simulation) -> None:
        values = self.model.diagnostics()
        self.writer(sim).append_series(sim.model.time,
                                       {k: values.get(k, math.nan) for k in self.model.SERIES})

    def snapshot(self, sim: Simulation) -> None:
        """A snapshot, unless one was written at this time already."""
        if self._last_snapshot != sim.model.time:
            self.writer(sim).append_snapshot(sim.model.time, self.model.snapshot())
            self._last_snapshot = sim.model.time

    def fields(self, sim: Simulation) -> None:
        target = self.writer(sim)
        target.append_fields(sim.model.time, self.model.fields())
        write_xdmf(self.path, target.field_times, target.layout["fields"], self.geometry["dx"],
                   self.geometry.get("y_faces"))

    def finish(self, sim: Simulation) -> None:
        """At ``stop_time``: the final snapshot, ``on_finish``, and the file closed (before the
        final checkpoint, which the loop writes after the other callbacks of the step)."""
        if sim.model.time < sim.stop_time * (1.0 - 1e-12):
            return
        self.snapshot(sim)
        if self.on_finish is not None:
            self.on_finish(sim)
        self.close()

    def flush(self, sim: Simulation) -> None:
        """Buffered series rows to the file (opening it, as a checkpoint may come before the
        first write of a resumed run; nothing once closed)."""
        if not self.closed:
            self.writer(sim).flush()

    def close(self) -> None:
        """Close the file, keeping every entry written (nothing before the first write)."""
        if self._writer is not None and not self.closed:
            self._writer.close()
            self.closed = True


@dataclass(frozen=True)
class RunFileWriter:
    """One stream of a ``RunOutput`` as a writer of the loop: ``write`` is the stream's,
    flushing and finalising are the file's (the file does each once for all its streams)."""

    output: RunOutput
    action: Callable[[Simulation], None]

    def write(self, simulation: Simulation) -> None:
        self.action(simulation)

    def flush(self, simulation: Simulation) -> None:
        self.output.flush(simulation)

    def finalize(self, simulation: Simulation) -> None:
        self.output.close()


def attach_run_output(simulation: Simulation, model: Any, config: Any,
                      scales: dict[str, Any], geometry: dict[str, Any],
                      on_finish: Callable[[Simulation], None] | None = None) -> None:
    """Series, snapshots and a final snapshot of ``model`` into ``[run] output``.

    ``model`` provides ``snapshot_layout()``, ``static()``, ``snapshot()``, ``diagnostics()`` and
    the attribute ``SERIES``, the names of the series (the DEM-only and the coupled models do).

    The series is written every ``series_interval`` (0: every model step) at the first step at
    or after each of its times, snapshots every ``snapshot_interval`` (0: only the final one;
    no second snapshot at the same time) on steps landed on their times (``Schedule.land``);
    ``on_finish(simulation)`` runs after the final snapshot, before the file is closed.
    With ``[run] fields_interval`` > 0 the model must also provide ``field_layout()`` and
    ``fields()`` (the coupled model does; ``bedload.io.fields``): 3-D fields are written at that
    spacing, each time followed by the XDMF file beside the run file.
    The file opens at the first write: a fresh run creates it, a run resumed from a
    checkpoint reopens it with ``RunWriter.resume`` at the checkpoint's time (so the file holds
    every entry once, as an uninterrupted run's); buffered series rows are flushed before
    every checkpoint, so a killed run loses none that its checkpoint has passed, and the loop
    closes the file however the run ends (early, or by an exception such as a blow-up).
    """
    output = RunOutput(model, config, scales, geometry, on_finish)
    run = config["run"]
    every = run["series_interval"]
    simulation.add_writer("series", Schedule(interval=every) if every > 0 else Schedule(every=1),
                          RunFileWriter(output, output.series))
    if run["snapshot_interval"] > 0:
        simulation.add_writer("snapshots", Schedule(interval=run["snapshot_interval"], land=True),
                              RunFileWriter(output, output.snapshot))
    if output.field_layout is not None:
        simulation.add_writer("fields", Schedule(interval=run["fields_interval"], land=True),
                              RunFileWriter(output, output.fields))
    simulation.add_writer("finish", Schedule(every=1), RunFileWriter(output, output.finish))
