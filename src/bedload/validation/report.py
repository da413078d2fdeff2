"""``bedload validate --report``: docs/validation.md, the speed–accuracy chart and the stability
map, built from the record files only (no number in them is typed by hand).

- ``docs/validation.md``: a summary line, then per case a table of every record (quantity,
  value, reference, source, error, tolerance, pass/fail, resolution, wall time, form).
- ``docs/validation/speed_accuracy.png``: error against wall time (log-log), one panel per
  topic, one curve per case, one point per resolution (``_chart_points``).
- ``docs/stability.md`` and ``docs/validation/stability_map.png``: the records of the cases whose
  name or topic starts with "stability", placed by the values varied in their ``parameters``
  (the first two parameter names give the axes), marked stable (value 1) or unstable (0).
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


def _stability_map(path: Path, records: list[Record]) -> Path:
    plt = _figure()
    grouped = _map_panels(records)
    columns = min(8, max(1, len(grouped)))
    rows = -(-max(1, len(grouped)) // columns)
    fig, grid = plt.subplots(rows, columns, figsize=(5 * columns, 4 * rows), squeeze=False)
    panel_axes = list(grid.ravel())
    for ax in panel_axes[len(grouped):]:
        ax.set_visible(False)
    if not grouped:
        panel_axes[0].text(0.5, 0.5, "no stability records yet", ha="center", va="center")
    for ax, (name, rs) in zip(panel_axes, grouped.items(), strict=False):
        params = _parameter_names(rs)
        x_name = params[0] if params else None
        y_name = params[1] if len(params) > 1 else None
        for stable, marker, colour, label in ((True, "o", "tab:green", "stable"),
                                              (False, "x", "tab:red", "unstable")):
            sel = [r for r in rs if _is_stable(r) is stable]
            if not sel:
                continue
            xs = [r.parameters.get(x_name, i) if x_name else i for i, r in enumerate(sel)]
            ys = [r.parameters.get(y_name, 0) if y_name else 0 for r in sel]
            ax.scatter(xs, ys, marker=marker, c=colour, label=label)
        ax.set_xlabel(x_name or "run")
        ax.set_ylabel(y_name or "")
        for name_, set_scale in ((x_name, ax.set_xscale), (y_name, ax.set_yscale)):
            values = [r.parameters.get(name_) for r in rs] if name_ else []
            if values and all(isinstance(v, (int, float)) and v > 0 for v in values) and \
                    max(values) >= 10 * min(values):
                set_scale("log")  # parameters spanning decades
        ax.set_title(name)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
