"""``bedload info CONFIG | RUN.h5 | --kinds``: what a config means, or what a run file holds.

For a config: the scene kind, every key of every section, the derived numbers of that kind
(with the symbol and description its ``derived_doc`` gives) and, when benchmark results exist in
``src/bedload/data/benchmarks/``, the kind's own estimate of the wall time. For an HDF5 file: a summary
of the run file (provenance, scales, geometry, series, snapshots, fields).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from bedload.config import Config, load_config
from bedload.errors import BedloadError


def main(args: argparse.Namespace) -> int:
    if args.kinds:
        print(kinds_text())
        return 0
    if args.target is None:
        raise BedloadError("bedload info: give a CONFIG or a run FILE (or --kinds)")
    path = Path(args.target)
    if not path.is_file():
        raise BedloadError(f"{path}: {'not a file' if path.exists() else 'no such file'}")
    if path.stat().st_size == 0:
        raise BedloadError(f"{path}: empty file, neither a config nor a run file")
    if _is_hdf5(path) or path.suffix.lower() in HDF5_SUFFIXES:
        print(run_file_text(path))
    else:
        print(config_text(load_config(path)))
    return 0


HDF5_SUFFIXES = (".h5", ".hdf5")
"""Names read as HDF5 even without the signature (so a broken one is not parsed as TOML)."""


def _is_hdf5(path: Path) -> bool:
    from bedload.io.hdf5 import SIGNATURE

    with path.open("rb") as f:
        return f.read(len(SIGNATURE)) == SIGNATURE


def kinds_text() -> str:
    from bedload.scenes import all_kinds

    kinds = all_kinds()
    width = max((len(n) for n in kinds), default=0)
    return "\n".join(f"{name:<{width}}  {kind.doc}" for name, kind in kinds.items())


def _number(value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return repr(value) if isinstance(value, str) else str(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e12:
        return str(int(value))
    return f"{value:.4g}"


def _value(value: Any) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(_number(v) for v in value) + "]"
    if value is None:
        return "(unset)"
    return _number(value)


def config_text(config: Config, results: Path | None = None) -> str:
    """The report ``bedload info CONFIG`` prints."""
    from bedload.scenes import get_kind

    kind = get_kind(config.kind)
    lines = [f"scene kind: {kind.name} - {kind.doc}"]
    if config.path:
        lines.append(f"config: {config.path}")
    for name, section in config.sections.items():
        if name == "scene":
            continue
        lines.append(f"[{name}]")
        lines.extend(f"  {key} = {_value(value)}" for key, value in section.items())
    lines.append("derived numbers:")
    rows = []
    for name, value in config.derived.items():
        symbol, _, description = kind.derived_doc.get(name, name).partition(": ")
        rows.append((symbol, _number(value), description or name))
    width = max((len(r[0]) for r in rows), default=0)
    vwidth = max((len(r[1]) for r in rows), default=0)
    lines.extend(f"  {s:<{width}} = {v:<{vwidth}}  {d}" for s, v, d in rows)
    lines.append(wall_time_text(config, results))
    if kind.name == "bedload_couette":
        from bedload.scenes.continuum_1d import rung0_line

        lines.append(rung0_line(config))
    return "\n".join(lines)


def load_benchmarks(directory: Path | None = None) -> dict[str, Any]:
    """Scene name -> content of ``src/bedload/data/benchmarks/<scene>.json`` (unreadable files skipped)."""
    from bedload.bench import results_dir

    directory = directory or results_dir()
    out: dict[str, Any] = {}
    for path in sorted(directory.glob("*.json")):
        try:
            out[path.stem] = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError):
            continue
    return out


def wall_time_text(config: Config, results: Path | None = None) -> str:
    """One line: the kind's wall-time estimate, or why there is none."""
    from bedload.scenes import get_kind

    kind = get_kind(config.kind)
    if kind.estimate_wall_s is None:
        return "wall time: no estimate for this scene kind"
    benchmarks = load_benchmarks(results)
    estimate = kind.estimate_wall_s(config, benchmarks) if benchmarks else None
    if estimate is None:
        return "wall time: no benchmark yet (`bedload bench coupled` measures one)"
    seconds, how = estimate
    return f"wall time: about {_duration(seconds)} ({how})"


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    if seconds < 172800:
        return f"{seconds / 3600:.3g} h"
    return f"{seconds / 86400:.3g} days"


def run_file_text(path: Path) -> str:
    """The summary ``bedload info RUN.h5`` prints."""
    from bedload.io.runfile import open_run

    with open_run(path) as run:
        attrs = run.attrs
        lines = [
            f"run file: {path}",
            f"  scene kind: {attrs.get('scene_kind', '?')}, schema version "
            f"{attrs.get('schema_version', '?')}, bedload {attrs.get('package_version', '?')} "
            f"(git {attrs.get('git_commit', '?')})",
            f"  threads: {attrs.get('threads', '?')}, seed: {attrs.get('seed', '?')}, "
            f"created: {attrs.get('created', '?')}",
        ]
        progress = _progress_line(run)
        if progress:
            lines.append(progress)
        lines.append("  scales: " + _mapping(run.scales))
        lines.append("  geometry: " + _mapping(run.geometry))
        times = run.snapshot_times
        lines.append(f"  snapshots: {len(times)}{_span(times)}")
        for name, shape in run.snapshot_layout().items():
            lines.append(f"    {name} {shape}")
        series = run.series
        t = series.get("t")
        count = 0 if t is None else len(t)
        lines.append(f"  series: {count} rows{_span(t)}; " + ", ".join(n for n in series if n != "t"))
        field_times = run.field_times
        if len(field_times):
            lines.append(f"  fields: {len(field_times)}{_span(field_times)}; "
                         + ", ".join(run.field_layout()))
        derived = run.derived
        if derived:
            lines.append("  derived: " + _mapping(derived))
    return "\n".join(lines)


def _progress_line(run: Any) -> str:
    """How far the run is: the last time written against the config's t_end (a run in progress
    writes its series at every checkpoint, so this is where its last checkpoint stands)."""
    import tomllib

    try:
        t_end = float(tomllib.loads(run.config_text)["run"]["t_end"])
    except (KeyError, TypeError, ValueError, tomllib.TOMLDecodeError):
        return ""
    times = [float(t[-1]) for t in (run.series.get("t", []), run.snapshot_times) if len(t)]
    if not times:
        return f"  progress: nothing written yet (t_end = {t_end:g})"
    reached = max(times)
    state = "finished" if reached >= t_end * (1 - 1e-9) else "not finished (or still running)"
    return (f"  progress: t = {reached:.6g} of t_end = {t_end:g} ({100 * reached / t_end:.1f} %), "
            f"{state}")


def _span(times: Any) -> str:
    if times is None or len(times) == 0:
        return ""
    return f" (t = {times[0]:.6g} .. {times[-1]:.6g})"


def _mapping(values: Mapping[str, Any]) -> str:
    def one(v: Any) -> str:
        if hasattr(v, "tolist"):
            v = v.tolist()
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(_number(x) for x in v) + "]"
        return _number(v)

    return ", ".join(f"{k} = {one(v)}" for k, v in values.items())
