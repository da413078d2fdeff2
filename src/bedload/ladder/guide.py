"""Which rung's measured error and cost apply to a scene: the ladder's summary and its nearest case.

``bedload ladder --report`` condenses the ladder's records (``docs/ladder/<case>.json`` and the
experiments' ``docs/ladder/experiments/experiments.json``) into ``SUMMARY_FILE``, which ships with
the package (decision 81): one point per measured case, with its (Re_p, θ, r), its cell, what was
measured against what (the finest resolved run's q, or an experiment's q_v) and each rung's
signed relative error and wall time there. ``bedload info CONFIG`` reads it and takes the case
nearest to the config's parameters (``nearest``); how near is measured in factors of Re_p, θ and
r, each against the factor within which a case counts as near (``NEAR``, decision 82).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from bedload.config import load_config
from bedload.ladder.experiments import read_record as read_experiments_record
from bedload.ladder.experiments import record_path
from bedload.ladder.records import read_record
from bedload.scenes.bedload_couette import dimensionless

SUMMARY_FILE = Path(__file__).resolve().parents[1] / "data" / "ladder" / "summary.json"
"""``bedload/data/ladder/summary.json``: shipped with the package, like the benchmark results."""

SUMMARY_FORMAT = "bedload-ladder-summary"

NEAR = {"Re_p": 2.0, "theta": 1.25, "density_ratio": 1.1}
"""A case is near a scene when each of its Re_p, θ and r is within this factor of the scene's."""


def _case_point(record: dict[str, Any], docs: Path) -> dict[str, Any]:
    config = load_config(docs.parent / record["config"])
    numbers, _ = dimensionless(config)
    rungs = {e["key"]: e for e in record["rungs"]}
    reference = rungs.get(record.get("reference"))
    measured = []
    for e in record["rungs"]:
        if "q" not in e or e is reference:
            continue
        error = (e.get("errors") or {}).get("q", {}).get("difference")
        measured.append({"label": e["label"], "wall_s": e.get("wall_s"),
                         "error": None if error is None else error / reference["q"]})
    return {"name": record["case"], "title": record["title"],
            "record": f"docs/ladder/{record['case']}.json", "config": record["config"],
            "Re_p": numbers.reynolds, "theta": numbers.shields,
            "density_ratio": numbers.density_ratio,
            "cell": {"box": list(config["geometry"]["box"]),
                     "count": config["particles"]["count"]},
            "quantity": "q",
            "reference": None if reference is None else {"label": reference["label"],
                                                         "wall_s": reference.get("wall_s")},
            "rungs": measured}


def _experiment_points(record: dict[str, Any]) -> list[dict[str, Any]]:
    points = []
    for experiment in record["experiments"]:
        for case in experiment.get("cases", []):
            rung0 = case["rung0"]
            points.append({
                "name": f"{experiment['key']}_{case['case']}",
                "title": f"{experiment['short']}, case {case['case']}",
                "record": "docs/ladder/experiments/experiments.json", "config": None,
                "Re_p": rung0["Re_p"], "theta": case["theta"],
                "density_ratio": experiment["density_ratio"], "cell": None,
                "quantity": "q_v = ∫ u_p dy",
                "reference": {"label": "measured", "wall_s": None},
                "rungs": [{"label": "rung 0, the paper's laws", "wall_s": rung0["wall_s"],
                           "error": rung0["ratio"] - 1.0}]})
    return points


def build_summary(records: list[dict[str, Any]], docs: Path) -> dict[str, Any]:
    """The summary of the case ``records`` and of the experiments' record under ``docs``."""
    points = [_case_point(r, docs) for r in records]
    if record_path(docs).exists():
        points += _experiment_points(read_experiments_record(record_path(docs)))
    return {"format": SUMMARY_FORMAT,
            "source": "bedload ladder --report, from docs/ladder/<case>.json and "
                      "docs/ladder/experiments/experiments.json (docs/ladder.md)",
            "points": points}


def write_summary(summary: dict[str, Any], path: Path = SUMMARY_FILE) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(summary, indent=1) + "\n")
    return path


def load_summary(path: Path = SUMMARY_FILE) -> dict[str, Any] | None:
    """The shipped summary, None where there is none; ``BedloadError`` if it is not one."""
    return read_record(path, SUMMARY_FORMAT) if path.exists() else None


def factors(point: dict[str, Any], parameters: dict[str, float]) -> dict[str, float]:
    """The scene's ``parameters`` (Re_p, θ, r) over the point's, by name."""
    return {name: parameters[name] / point[name] for name in NEAR}


def distance(point: dict[str, Any], parameters: dict[str, float]) -> float:
    """Each factor's logarithm over that of its ``NEAR`` factor, combined as a Euclidean norm:
    at most 1 in every component is near."""
    return math.hypot(*(math.log(f) / math.log(NEAR[n]) for n, f in factors(point, parameters).items()))


def is_near(point: dict[str, Any], parameters: dict[str, float]) -> bool:
    return all(abs(math.log(f)) <= math.log(NEAR[n]) * (1 + 1e-9)
               for n, f in factors(point, parameters).items())


def nearest(points: list[dict[str, Any]], parameters: dict[str, float],
            measured: bool) -> dict[str, Any] | None:
    """The point nearest to ``parameters`` among those with (``measured``) or without a reference
    to measure errors against; None if there is none."""
    pool = [p for p in points if (p["reference"] is not None) == measured]
    return min(pool, key=lambda p: distance(p, parameters), default=None)
