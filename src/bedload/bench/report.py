"""``bedload bench --report``: docs/performance.md from src/bedload/data/benchmarks/*.json only.

One section per result file: the machine it was measured on, then a table with one row per
measured configuration and one column per key present in any of them (``breakdown`` entries
become ``breakdown.<part>`` columns). No number is typed by hand.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from bedload.bench import results_dir
from bedload.reporting import GENERATED, markdown_table


def _flatten(entry: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in entry.items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": v for k, v in value.items()})
        else:
            out[key] = value
    return out


def write_report(results_directory: Path | None = None, output: Path | None = None) -> Path:
    """Rebuild the performance page; returns its path."""
    results_directory = results_directory or results_dir()
    output = output or Path(__file__).resolve().parents[3] / "docs" / "performance.md"
    lines = [
        "# Performance",
        "",
        GENERATED.format(command="bedload bench --report")
        + " Results: `src/bedload/data/benchmarks/<scene>.json`, measured by `bedload bench SCENE`.",
    ]
    files = sorted(results_directory.glob("*.json")) if results_directory.exists() else []
    if not files:
        lines += ["", "No benchmark results yet."]
    for path in files:
        doc = json.loads(path.read_text())
        machine = doc.get("machine", {})
        entries = [_flatten(e) for e in doc.get("scenes", [])]
        columns: list[str] = []
        for e in entries:
            columns.extend(k for k in e if k not in columns)
        lines += [
            "",
            f"## {path.stem}",
            "",
            "Machine: " + ", ".join(f"{k} {v}" for k, v in machine.items()) + ".",
            "",
            markdown_table(columns, [[e.get(c) for c in columns] for e in entries]),
        ]
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text("\n".join(lines) + "\n")
    return output
