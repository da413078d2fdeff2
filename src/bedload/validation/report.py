"""``bedload validate --report``: docs/validation.md, the speed–accuracy chart and the stability
map, built from the record files only (no number in them is typed by hand).

- ``docs/validation.md``: a summary line, then per case a table of every record (quantity,
  value, reference, source, error, tolerance, pass/fail, resolution, wall time, form).
- ``docs/validation/speed_accuracy.png``: error against wall time (log-log), one panel per
  topic, one curve per case, one point per resolution (``_chart_points``).
- ``docs/stability.md`` and ``docs/validation/stability_map.png``: the records of the cases whose
  name or topic starts with "stability", placed by the values varied in their ``parameters``
  (a case that varies a scheme or a bed gets a grid with one row per scheme; a case of numbers
  only, or one scheme of the column map, is placed by its first two parameters), marked
  stable (value 1) or unstable (0).
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

from bedload.reporting import GENERATED, markdown_table
from bedload.validation import Record, ValidationCase, all_cases, read_records, records_dir


def write_report(
    records_directory: Path | None = None,
    docs_directory: Path | None = None,
    cases: dict[str, ValidationCase] | None = None,
) -> list[Path]:
    """Rebuild the validation documents from ``records_directory``; returns the files written."""
    records_directory = records_directory or records_dir()
    docs = docs_directory or records_dir().parents[1]
    cases = all_cases() if cases is None else cases
    records = read_records(records_directory) if records_directory.exists() else []
    figures = docs / "validation"
    figures.mkdir(parents=True, exist_ok=True)
    # the reproduction's records have their own page (bedload.reproduction.report)
    records = [r for r in records if not _is_reproduction(r, cases)]
    stability = [r for r in records if _is_stability(r, cases)]
    written = [
        _write_validation_md(docs / "validation.md", records, cases),
        _speed_accuracy_chart(figures / "speed_accuracy.png", records, cases),
        _write_stability_md(docs / "stability.md", stability),
        _stability_map(figures / "stability_map.png", stability),
    ]
    return written


def _is_reproduction(record: Record, cases: dict[str, ValidationCase]) -> bool:
    case = cases.get(record.case)
    return bool(case and case.topic == "reproduction")


def _is_stability(record: Record, cases: dict[str, ValidationCase]) -> bool:
    case = cases.get(record.case)
    return record.case.startswith("stability") or bool(case and case.topic.startswith("stability"))


def _error(r: Record) -> Any:
    if r.kind == "range":
        return None
    if r.rel_error is not None and r.kind == "relative":
        return r.rel_error
    if r.kind == "bound":
        return r.value
    return abs(r.value - float(r.reference))


def _by_case(records: list[Record]) -> dict[str, list[Record]]:
    out: dict[str, list[Record]] = defaultdict(list)
    for r in records:
        out[r.case].append(r)
    return dict(sorted(out.items()))


def _write_validation_md(path: Path, records: list[Record], cases: dict[str, ValidationCase]) -> Path:
    grouped = _by_case(records)
    passed = sum(r.passed for r in records)
    failing = [name for name, rs in grouped.items() if not all(r.passed for r in rs)]
    lines = [
        "# Validation",
        "",
        GENERATED.format(command="bedload validate --report")
        + " Records: `docs/validation/records/<case>.json`.",
        "",
        f"**{len(records)} records in {len(grouped)} cases: {passed} passed, "
        f"{len(records) - passed} failed**"
        + (f" (failing cases: {', '.join(failing)})." if failing else "."),
        "",
        "Error: relative error for `relative` records, |value − reference| for `absolute` and "
        "`order`, the value itself for `bound`; `range` records pass inside [low, high].",
        "",
        "![speed-accuracy](validation/speed_accuracy.png)",
        "",
        "The reproduction of the paper's reference case has its own page, built the same way "
        "from its records: docs/reproduction.md.",
    ]
    for name, rs in grouped.items():
        case = cases.get(name)
        lines += ["", f"## {name}" + (f": {case.title}" if case else ""), ""]
        if case:
            lines += [f"Reference: {case.reference_source.rstrip('.')}. "
                      f"Tolerance: {case.tolerance_note.rstrip('.')}.", ""]
        rows = [
            (r.quantity, r.kind, r.value, r.reference, r.reference_source, _error(r), r.tolerance,
             "pass" if r.passed else "**FAIL**", r.resolution, r.wall_s, r.form)
            for r in rs
        ]
        lines.append(markdown_table(
            ["quantity", "kind", "value", "reference", "source", "error", "tolerance", "result",
             "resolution", "wall time (s)", "form"], rows))
    path.write_text("\n".join(lines) + "\n")
    return path


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _chart_points(records: list[Record]) -> dict[Any, tuple[float, float]]:
    """One case's (wall time, error) per nominal resolution.

    A record with a relative error, a wall time and a scalar resolution gives a point at the
    resolution rounded to an integer (the arrays of one case have slightly different d/Δx at
    one nominal resolution); an ``order`` record gives its run's error at each of its
    resolutions, when its ``parameters`` carry ``errors``, ``resolutions`` and ``walls``. At a
    resolution the case's error is its worst record and its wall time the longest run.
    """
    points: dict[Any, tuple[float, float]] = {}

    def add(resolution: Any, wall: float, error: float) -> None:
        old_wall, old_error = points.get(resolution, (0.0, 0.0))
        points[resolution] = (max(old_wall, wall), max(old_error, error))

    for r in records:
        params = r.parameters
        if r.kind == "order":
            if {"errors", "resolutions", "walls"} <= set(params):
                for n, wall, error in zip(params["resolutions"], params["walls"], params["errors"],
                                          strict=True):
                    if error > 0:
                        add(round(float(n)), float(wall), float(error))
            continue
        if (r.rel_error is None or r.rel_error <= 0 or r.wall_s is None
                or not isinstance(r.resolution, (int, float))):
            continue
        add(round(float(r.resolution)), float(r.wall_s), float(r.rel_error))
    return points


def _speed_accuracy_chart(path: Path, records: list[Record], cases: dict[str, ValidationCase]) -> Path:
    """Error against wall time, one panel per topic, one curve per case (``_chart_points``)."""
    plt = _figure()
    curves: dict[str, list[tuple[str, dict[Any, tuple[float, float]]]]] = defaultdict(list)
    for name, rs in _by_case(records).items():
        points = _chart_points(rs)
        if points:
            topic = cases[name].topic if name in cases else name.split("_")[0]
            curves[topic].append((name, points))
    topics = sorted(curves) or ["(none)"]
    fig, axes = plt.subplots(1, len(topics), figsize=(4.2 * len(topics), 4.2), squeeze=False)
    for ax, topic in zip(axes[0], topics, strict=True):
        for name, points in curves.get(topic, []):
            ordered = sorted(points.items())  # along the refinement path
            walls = [p[1][0] for p in ordered]
            errors = [p[1][1] for p in ordered]
            (line,) = ax.loglog(walls, errors, "o-", label=name.removeprefix(f"{topic}_"))
            for (resolution, _), w, e in zip(ordered, walls, errors, strict=True):
                ax.annotate(str(resolution), (w, e), textcoords="offset points", xytext=(3, 3),
                            fontsize=6, color=line.get_color())
        if topic in curves:
            ax.legend(fontsize=6)
        else:
            ax.text(0.5, 0.5, "no records with error, wall time and resolution yet",
                    ha="center", va="center", transform=ax.transAxes)
        ax.set_title(topic, fontsize=9)
        ax.set_xlabel("wall time of one run (s)")
    axes[0][0].set_ylabel("error (worst record at a resolution)")
    fig.suptitle("speed against accuracy; labels: resolution (cells or d/Δx)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _parameter_names(records: list[Record]) -> list[str]:
    names: list[str] = []
    for r in records:
        names.extend(k for k in r.parameters if k not in names)
    return names


def _is_stable(r: Record) -> bool:
    """Stability records carry 1 for a stable run and 0 for an unstable one; ``passed`` says
    whether the code's guard predicted it (see bedload/validation/cases/stability.py)."""
    return r.value >= 0.5


def _write_stability_md(path: Path, records: list[Record]) -> Path:
    lines = [
        "# Stability map",
        "",
        GENERATED.format(command="bedload validate --report")
        + " From the records of the `stability*` cases.",
        "",
    ]
    if not records:
        lines.append("No stability records yet.")
    else:
        stable = sum(_is_stable(r) for r in records)
        agree = sum(r.passed for r in records)
        lines += [f"**{len(records)} runs: {stable} stable, {len(records) - stable} unstable; "
                  f"the code's guard predicted {agree} of {len(records)}.**",
                  "", "![stability map](validation/stability_map.png)"]
    for name, rs in _by_case(records).items():
        params = _parameter_names(rs)
        rows = [[r.parameters.get(p) for p in params]
                + [r.quantity, r.value, "stable" if _is_stable(r) else "**unstable**",
                   "yes" if r.passed else "**no**", r.resolution]
                for r in rs]
        lines += ["", f"## {name}", "",
                  markdown_table([*params, "quantity", "value", "result", "guard agrees",
                                  "resolution"], rows)]
    path.write_text("\n".join(lines) + "\n")
    return path


def _map_panels(records: list[Record]) -> dict[str, list[Record]]:
    """One panel per case; a case whose two leading parameters are numbers and whose records
    name a ``scheme`` gets one panel per scheme (a 2-D map of each scheme)."""
    panels: dict[str, list[Record]] = {}
    for name, rs in _by_case(records).items():
        leading = _parameter_names(rs)[:2]
        numeric = len(leading) == 2 and all(
            isinstance(r.parameters.get(k), (int, float)) and not isinstance(r.parameters.get(k), bool)
            for r in rs for k in leading)
        if not numeric or not all("scheme" in r.parameters for r in rs):
            panels[name] = rs
            continue
        for r in rs:
            panels.setdefault(f"{name}: {r.parameters['scheme']}", []).append(r)
    return panels


def _categorical_axes(records: list[Record]) -> tuple[str | None, list[str]] | None:
    """(x, y names) of a case whose varied inputs include words (a scheme, a bed): x the first
    numeric input, y the varied word inputs; None for a case whose varied inputs are numbers. Inputs are the
    leading parameters up to the first result the cases record (``RESULTS``)."""
    inputs = []
    for name in _parameter_names(records):
        if name in RESULTS:
            break
        inputs.append(name)
    words = [n for n in inputs if any(isinstance(r.parameters.get(n), str) for r in records)]
    varied = [n for n in words if len({r.parameters.get(n) for r in records}) > 1]
    if not varied:
        return None
    numbers = [n for n in inputs if n not in words]
    return (numbers[0] if numbers else None), varied


RESULTS = ("decay", "growth", "steps", "problem", "refused")
"""Parameters the stability cases record as results of a run, not as its inputs."""


def _draw_categorical(ax: Any, records: list[Record], x_name: str | None, y_names: list[str]) -> None:
    """Stable/unstable marks on a grid: one row per value of ``y_names`` (in record order),
    one column per value of ``x_name`` (ascending)."""
    def label(r: Record) -> str:
        return ", ".join(str(r.parameters.get(n)) for n in y_names)

    rows = list(dict.fromkeys(label(r) for r in records))
    columns = sorted({r.parameters.get(x_name) for r in records}) if x_name else [None]
    for stable, marker, colour, text in ((True, "o", "tab:green", "stable"),
                                         (False, "x", "tab:red", "unstable")):
        sel = [r for r in records if _is_stable(r) is stable]
        if sel:
            ax.scatter([columns.index(r.parameters.get(x_name)) if x_name else 0 for r in sel],
                       [rows.index(label(r)) for r in sel], marker=marker, c=colour, s=80,
                       label=text)
    ax.set_yticks(range(len(rows)), rows, fontsize=8)
    ax.set_ylim(len(rows) - 0.5, -0.5)
    ax.set_xticks(range(len(columns)), [f"{c:g}" if c is not None else "" for c in columns])
    ax.set_xlim(-0.5, len(columns) - 0.5)
    ax.set_xlabel(x_name or "")
    ax.grid(True, alpha=0.3)


def _draw_numeric(ax: Any, records: list[Record]) -> None:
    """Stable/unstable marks placed by the first two parameters (log axes where they span a
    decade)."""
    params = _parameter_names(records)
    x_name = params[0] if params else None
    y_name = params[1] if len(params) > 1 else None
    for stable, marker, colour, label in ((True, "o", "tab:green", "stable"),
                                          (False, "x", "tab:red", "unstable")):
        sel = [r for r in records if _is_stable(r) is stable]
        if not sel:
            continue
        xs = [r.parameters.get(x_name, i) if x_name else i for i, r in enumerate(sel)]
        ys = [r.parameters.get(y_name, 0) if y_name else 0 for r in sel]
        ax.scatter(xs, ys, marker=marker, c=colour, label=label)
    ax.set_xlabel(x_name or "run")
    ax.set_ylabel(y_name or "")
    for name_, set_scale in ((x_name, ax.set_xscale), (y_name, ax.set_yscale)):
        values = [r.parameters.get(name_) for r in records] if name_ else []
        if values and all(isinstance(v, (int, float)) and v > 0 for v in values) and \
                max(values) >= 10 * min(values):
            set_scale("log")  # parameters spanning decades


def _stability_map(path: Path, records: list[Record]) -> Path:
    """One figure: first the cases that vary a scheme or a bed (a grid of marks per case, the
    schemes as rows), then the cases of numbers only, and the per-scheme 2-D maps, four to a
    row."""
    plt = _figure()
    grouped = _map_panels(records)
    categorical = {n: (rs, spec) for n, rs in grouped.items()
                   if (spec := _categorical_axes(rs)) is not None}
    numeric = {n: rs for n, rs in grouped.items() if n not in categorical}
    columns = 4
    numeric_rows = -(-len(numeric) // columns)
    heights = [0.35 * len({tuple(r.parameters.get(k) for k in spec[1]) for r in rs}) + 1.2
               for rs, spec in categorical.values()] + [3.2] * numeric_rows
    fig = plt.figure(figsize=(16, max(3.0, sum(heights))), layout="constrained")
    if not grouped:
        fig.text(0.5, 0.5, "no stability records yet", ha="center", va="center")
    parts = fig.subfigures(len(heights), 1, height_ratios=heights, squeeze=False)[:, 0] if heights else []
    for part, (name, (rs, (x_name, y_names))) in zip(parts, categorical.items(), strict=False):
        ax = part.subplots()
        _draw_categorical(ax, rs, x_name, y_names)
        ax.set_title(name)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    names = list(numeric)
    for row, part in enumerate(parts[len(categorical):]):
        axes = part.subplots(1, columns, squeeze=False)[0]
        for col, ax in enumerate(axes):
            index = row * columns + col
            if index >= len(names):
                ax.set_visible(False)
                continue
            _draw_numeric(ax, numeric[names[index]])
            ax.set_title(names[index], fontsize=9)
            ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
