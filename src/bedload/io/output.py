"""Run-file output of a simulation: series, snapshots and a final snapshot on schedules.

Shared by every scene kind whose model has the snapshot interface (DEM-only and coupled runs),
so that creating, resuming and closing a run file is written once.
"""

from __future__ import annotations

import math
from typing import Any

from bedload.errors import ConfigError
from bedload.io.checkpoint import load_checkpoint
from bedload.io.fields import write_xdmf
from bedload.io.runfile import RunWriter, run_attributes
from bedload.simulation import Schedule, Simulation


def attach_run_output(simulation: Simulation, model: Any, config: Any,
                      scales: dict[str, Any], geometry: dict[str, Any],
                      on_finish: Any = None) -> None:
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
    The writer opens at the first callback: a fresh run creates the file, a run resumed from a
    checkpoint reopens it with ``RunWriter.resume`` at the checkpoint's time (so the file holds
    every entry once, as an uninterrupted run's); buffered series rows are flushed before
    every checkpoint (``Simulation.before_checkpoint``), so a killed run loses none that its
    checkpoint has passed.
    """
    run = config["run"]
    snapshots, ragged = model.snapshot_layout()
    fields = None
    if run["fields_interval"] > 0:
        if not hasattr(model, "field_layout"):
            raise ConfigError(f"run.fields_interval = {run['fields_interval']:g}: scene kind "
                              f"{config.kind!r} has no 3-D fields to write (set it to 0)")
        fields = model.field_layout()
    output: dict[str, Any] = {"writer": None, "last_snapshot": None, "closed": False}

    def writer(sim: Simulation) -> RunWriter:
        if output["writer"] is None:
            if sim.model.iteration > 0 and sim.last_good_checkpoint is not None:
                time = float(load_checkpoint(sim.last_good_checkpoint)["simulation"]["time"])
                output["writer"] = RunWriter.resume(run["output"], time,
                                                    config_changes=sim.config_changes)
            else:
                output["writer"] = RunWriter.create(
                    run["output"], attrs=run_attributes(config),
                    scales=scales, geometry=geometry, derived=dict(config.derived),
                    static=model.static(), snapshots=snapshots, ragged=ragged,
                    fields=fields, series=model.SERIES,
                )
        return output["writer"]

    def series(sim: Simulation) -> None:
        values = model.diagnostics()
        writer(sim).append_series(sim.model.time,
                                  {k: values.get(k, math.nan) for k in model.SERIES})

    def snapshot(sim: Simulation) -> None:
        if output["last_snapshot"] != sim.model.time:
            writer(sim).append_snapshot(sim.model.time, model.snapshot())
            output["last_snapshot"] = sim.model.time

    def write_fields(sim: Simulation) -> None:
        target = writer(sim)
        target.append_fields(sim.model.time, model.fields())
        write_xdmf(run["output"], target.field_times, target.layout["fields"], geometry["dx"])

    def flush(sim: Simulation) -> None:
        if not output["closed"]:  # the final checkpoint comes after ``finish`` closed the file
            writer(sim).flush()

    def finish(sim: Simulation) -> None:
        if sim.model.time < sim.stop_time * (1.0 - 1e-12):
            return
        snapshot(sim)
        if on_finish is not None:
            on_finish(sim)
        writer(sim).close()
        output["closed"] = True

    every = run["series_interval"]
    simulation.add_callback("series", Schedule(interval=every) if every > 0 else Schedule(every=1),
                            series)
    if run["snapshot_interval"] > 0:
        simulation.add_callback("snapshots", Schedule(interval=run["snapshot_interval"], land=True),
                                snapshot)
    if fields is not None:
        simulation.add_callback("fields", Schedule(interval=run["fields_interval"], land=True),
                                write_fields)
    def close_early(sim: Simulation) -> None:  # stopped before t_end: no final snapshot
        if not output["closed"]:
            writer(sim).close()
            output["closed"] = True

    simulation.before_checkpoint.append(flush)
    simulation.after_early_stop.append(close_early)
    simulation.add_callback("finish", Schedule(every=1), finish)
