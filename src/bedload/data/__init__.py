"""Data shipped with the package.

``reference/`` holds the published reference tables the validation cases compare with, each with
its publication in its header (see its README), and the values the paper prints
(``fry_2024_values.csv``: ``published``, ``published_for_case``).
"""

from __future__ import annotations

import csv
import functools
import math
from dataclasses import dataclass
from pathlib import Path

REFERENCE_DIR = Path(__file__).resolve().parent / "reference"
"""Folder of the published reference tables (CSV, ``#`` comment lines give the source)."""

PAPER_VALUES_FILE = REFERENCE_DIR / "fry_2024_values.csv"
"""The values printed in Fry et al., Phys. Rev. Fluids 9, 024304 (2024), with where each is
printed (equation, table, figure or section)."""


@dataclass(frozen=True)
class PublishedValue:
    """A value the paper prints: for every case (``re_p``, ``theta`` None) or for one case of
    Table I; ``spread`` is the ± printed beside it (None if none)."""

    key: str
    value: float
    source: str
    re_p: float | None = None
    theta: float | None = None
    spread: float | None = None


def _optional(text: str) -> float | None:
    return float(text) if text.strip() else None


@functools.cache
def published_values() -> tuple[PublishedValue, ...]:
    """Every row of ``PAPER_VALUES_FILE``."""
    with PAPER_VALUES_FILE.open(newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return tuple(PublishedValue(r["key"], float(r["value"]), r["source"], _optional(r["Re_p"]),
                                _optional(r["theta"]), _optional(r["spread"])) for r in rows)


def published(key: str) -> PublishedValue:
    """The paper's value ``key`` that belongs to no single case (``KeyError`` if it has none)."""
    for v in published_values():
        if v.key == key and v.re_p is None:
            return v
    raise KeyError(f"{PAPER_VALUES_FILE.name} has no all-case value {key!r}")


def published_for_case(key: str, re_p: float, theta: float) -> PublishedValue | None:
    """The paper's value ``key`` for the case (Re_p, θ), or None where the paper prints none."""
    for v in published_values():
        if (v.key == key and v.re_p is not None and v.theta is not None
                and math.isclose(v.re_p, re_p, rel_tol=1e-6) and math.isclose(v.theta, theta, rel_tol=1e-6)):
            return v
    return None
