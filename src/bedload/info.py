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

from bedload.bench import results_dir
from bedload.config import Config, load_config
from bedload.errors import BedloadError
from bedload.io.hdf5 import SIGNATURE
from bedload.io.runfile import open_run
from bedload.ladder import guide
from bedload.scenes import all_kinds, get_kind
from bedload.scenes.bedload_couette import dimensionless
from bedload.scenes.continuum_1d import rung0_line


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
    with path.open("rb") as f:
        return f.read(len(SIGNATURE)) == SIGNATURE


def kinds_text() -> str:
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


def config_text(config: Config, results: Path | None = None, summary: Path | None = None) -> str:
    """The report ``bedload info CONFIG`` prints (``results``: the benchmark folder, ``summary``:
    the ladder's summary; the shipped ones unless given)."""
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
        lines.append(rung0_line(config))
    if kind.name in LADDER_KINDS:
        lines.append(ladder_text(config, summary))
    return "\n".join(lines)


LADDER_KINDS = ("bedload_couette", "bedload_unresolved", "continuum_1d")
"""The scene kinds of the fidelity ladder's rungs: the same cell, the same (r, Re_p, θ)."""


def ladder_text(config: Config, summary: Path | None = None) -> str:
    """What the ladder measured nearest to the config's (Re_p, θ, r): each rung's error and cost
    at the nearest case with a reference (resolved run or experiment), how near it is, and, if a
    case without a reference is nearer, what the rungs cost there (``bedload.ladder.guide``)."""
    data = guide.load_summary(summary or guide.SUMMARY_FILE)
    if data is None:
        return ("fidelity ladder: no summary shipped (`bedload ladder --report` writes "
                "src/bedload/data/ladder/summary.json)")
    numbers, _ = dimensionless(config)
    here = {"Re_p": numbers.reynolds, "theta": numbers.shields,
            "density_ratio": numbers.density_ratio}
    near = ", ".join(f"{f:g} of {SYMBOLS[n]}" for n, f in guide.NEAR.items())
    lines = [f"fidelity ladder (docs/ladder.md; near: within a factor {near}):"]
    measured = guide.nearest(data["points"], here, measured=True)
    if measured is None:
        lines.append("  no case has a resolved run or a measurement to measure errors against")
    elif guide.is_near(measured, here):
        lines.append(f"  nearest measured case: {_where(measured, here)}")
        lines.extend(_rung_lines(measured, config))
    else:
        lines.append(f"  no measured case is near: the nearest, {_where(measured, here)}; its "
                     "errors are not known to hold here:")
        lines.extend(_rung_lines(measured, config))
    other = guide.nearest(data["points"], here, measured=False)
    if other is not None and (measured is None or guide.distance(other, here)
                              < guide.distance(measured, here)):
        costs = ", ".join(f"{r['label']} {_duration(r['wall_s'])}" for r in other["rungs"]
                          if r["wall_s"] is not None)
        lines.append(f"  nearer, without a resolved run: {_where(other, here)}; there "
                     f"{costs}, errors not measured")
    return "\n".join(lines)


SYMBOLS = {"Re_p": "Re_p", "theta": "θ", "density_ratio": "r"}


def _where(point: dict[str, Any], here: dict[str, float]) -> str:
    differ = {n: f for n, f in guide.factors(point, here).items() if abs(f - 1.0) > 1e-9}
    how = ("the same Re_p, θ and r" if not differ else "here " + " and ".join(
        f"{SYMBOLS[n]} is {f:.3g} times" for n, f in differ.items()) + " the case's")
    return (f"{point['title']} (`{point['name']}`, Re_p = {_number(point['Re_p'])}, "
            f"θ = {_number(point['theta'])}, r = {_number(point['density_ratio'])}): {how}")


def _rung_lines(point: dict[str, Any], config: Config) -> list[str]:
    ref = point["reference"]
    against = f"the reference ({ref['label']})"
    lines = []
    cell = point.get("cell")
    if cell is not None:
        box, count = list(config["geometry"]["box"]), config["particles"]["count"]
        if cell["box"] != box or cell["count"] != count:
            lines.append(f"    measured on the case's cell, {_box(cell['box'])} d with "
                         f"{cell['count']} grains ({point['config']}), not this one, "
                         f"{_box(box)} d with {count} grains")
    for r in point["rungs"]:
        error = r["error"]
        what = ("no error measured" if error is None else
                f"{point['quantity']} {_percent(abs(error))} % "
                f"{'above' if error > 0 else 'below'} {against}")
        cost = "" if r["wall_s"] is None else f", in {_duration(r['wall_s'])}"
        lines.append(f"    {r['label']}: {what}{cost}")
    if ref["wall_s"] is not None:
        lines.append(f"    the reference, {ref['label']}: took {_duration(ref['wall_s'])}")
    return lines


def _box(box: list[float]) -> str:
    return " × ".join(_number(float(v)) for v in box)


def _percent(fraction: float) -> str:
    value = 100.0 * fraction
    return f"{value:.0f}" if value >= 10 else f"{value:.2g}"


def load_benchmarks(directory: Path | None = None) -> dict[str, Any]:
    """Scene name -> content of ``src/bedload/data/benchmarks/<scene>.json`` (unreadable files skipped)."""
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
    if seconds < 1:
        return f"{1e3 * seconds:.3g} ms"
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    if seconds < 172800:
        return f"{seconds / 3600:.3g} h"
    return f"{seconds / 86400:.3g} days"


def run_file_text(path: Path) -> str:
    """The summary ``bedload info RUN.h5`` prints."""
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
