"""The one registry of validation cases.

A case is a function ``run(form) -> list[Record]`` registered with ``@validation_case``;
it declares its config, its quick and full parameters, its reference with the source, and its
tolerance, which is fixed (from measured convergence) before the comparison and never widened
after a failure. Cases live in ``bedload/validation/cases/<topic>.py`` (one module per topic,
imported automatically), so adding a case never means editing a shared list. The quick and
full parameters are the case's own: ``run`` is given the mapping of the form being run and
reads its numbers there, so each is written once.

``bedload validate`` runs the full forms and writes ``docs/validation/records/<case>.json``;
CI's pytest runs every quick form and asserts every record passed; ``bedload validate
--report`` rebuilds ``docs/validation.md``, the speed–accuracy chart and the stability map from
the record files (``bedload.validation.report``).
"""

from __future__ import annotations

import importlib
import json
import math
import pkgutil
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

from bedload.errors import BedloadError

RecordKind = Literal["relative", "absolute", "bound", "range", "order"]


@dataclass(frozen=True)
class Record:
    """One compared quantity: one entry of a case's record file (``docs/validation/records/<case>.json``).

    kind:
      relative  passed = |value − reference| / |reference| <= tolerance
      absolute  passed = |value − reference| <= tolerance
      bound     passed = value <= tolerance (an upper bound; ``reference`` is the ideal, often 0)
      range     passed = reference[0] <= value <= reference[1] (``tolerance`` unused, None)
      order     an observed order of convergence; passed = |value − reference| <= tolerance
    ``parameters`` holds what was varied (resolution, density ratio, CFL...), for the charts.
    """

    case: str
    quantity: str
    kind: RecordKind
    value: float
    reference: Any
    reference_source: str
    rel_error: float | None
    tolerance: float | None
    passed: bool
    resolution: Any = None
    wall_s: float | None = None
    form: str = "full"
    parameters: Mapping[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        out = asdict(self)
        out["parameters"] = dict(self.parameters)
        return out


CaseRun = Callable[[Mapping[str, Any]], list[Record]]
"""A case: the records of one form, from that form's parameters."""


def compare(
    case: str,
    quantity: str,
    kind: RecordKind,
    value: float,
    reference: Any,
    tolerance: float | None,
    source: str,
    *,
    resolution: Any = None,
    wall_s: float | None = None,
    form: str = "full",
    parameters: Mapping[str, Any] | None = None,
) -> Record:
    """Build a ``Record``, deciding ``passed`` from ``kind`` (a NaN value never passes)."""
    value = float(value)
    rel_error: float | None = None
    if kind == "range":
        lo, hi = (float(reference[0]), float(reference[1]))
        passed = lo <= value <= hi
        reference = [lo, hi]
    else:
        ref = float(reference)
        err = abs(value - ref)
        rel_error = err / abs(ref) if ref != 0 else None
        if kind == "relative":
            passed = rel_error is not None and rel_error <= tolerance
        elif kind in ("absolute", "order"):
            passed = err <= tolerance
        elif kind == "bound":
            passed = value <= tolerance
        else:
            raise ValueError(f"unknown record kind {kind!r}")
        reference = ref
    passed = bool(passed) and math.isfinite(value)
    return Record(
        case, quantity, kind, value, reference, source, rel_error, tolerance, passed,
        resolution, wall_s, form, dict(parameters or {}),
    )


@dataclass(frozen=True)
class ValidationCase:
    """A registered case: what it checks, against what, how tightly, and how to run it."""

    name: str
    title: str
    reference_source: str
    tolerance_note: str
    run: CaseRun
    config: str | None = None
    topic: str = ""
    quick: Mapping[str, Any] = field(default_factory=dict)
    full: Mapping[str, Any] = field(default_factory=dict)

    def records(self, quick: bool) -> list[Record]:
        """The records of the quick or the full form: ``run`` given that form's parameters."""
        return self.run(self.quick if quick else self.full)


_CASES: dict[str, ValidationCase] = {}
_LOADED = False


def validation_case(
    name: str,
    *,
    title: str,
    reference_source: str,
    tolerance_note: str,
    config: str | None = None,
    topic: str = "",
    quick: Mapping[str, Any] | None = None,
    full: Mapping[str, Any] | None = None,
) -> Callable[[CaseRun], CaseRun]:
    """Decorator registering ``run(form) -> list[Record]`` as a validation case; ``form`` is
    ``quick`` or ``full``, the parameters of the form being run."""

    def register(run: CaseRun) -> CaseRun:
        if name in _CASES:
            raise RuntimeError(f"validation case {name!r} registered twice")
        quick_params, full_params = dict(quick or {}), dict(full or {})
        _CASES[name] = ValidationCase(
            name, title, reference_source, tolerance_note, run, config, topic,
            quick_params, full_params,
        )
        return run

    return register


def all_cases() -> dict[str, ValidationCase]:
    """Every registered case by name (imports ``bedload.validation.cases.*`` on first call)."""
    global _LOADED
    if not _LOADED:
        package = importlib.import_module(f"{__name__}.cases")
        for info in pkgutil.iter_modules(package.__path__):
            importlib.import_module(f"{package.__name__}.{info.name}")
        _LOADED = True
    return dict(sorted(_CASES.items()))


def records_dir() -> Path:
    """``docs/validation/records`` of the source checkout this package runs from."""
    return Path(__file__).resolve().parents[3] / "docs" / "validation" / "records"


def run_case(name: str, quick: bool) -> list[Record]:
    """Run one case; the records carry the form (quick/full) and the case's wall time."""
    cases = all_cases()
    if name not in cases:
        raise BedloadError(f"unknown validation case {name!r}; `bedload validate --list` lists them")
    start = time.perf_counter()
    records = cases[name].records(quick)
    elapsed = time.perf_counter() - start
    form = "quick" if quick else "full"
    out = []
    for r in records:
        if r.case != name:
            raise RuntimeError(f"case {name!r} returned a record of case {r.case!r}")
        wall = r.wall_s if r.wall_s is not None else elapsed
        out.append(Record(**{**r.to_json(), "form": form, "wall_s": wall}))
    return out


def write_records(name: str, records: list[Record], directory: Path | None = None) -> Path:
    """Write ``<directory>/<case>.json`` (default: ``docs/validation/records``)."""
    directory = directory or records_dir()
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{name}.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps([r.to_json() for r in records], indent=1) + "\n")
    tmp.replace(path)
    return path


def read_records(directory: Path | None = None) -> list[Record]:
    """Every record of every record file in ``directory``."""
    directory = directory or records_dir()
    out: list[Record] = []
    for path in sorted(directory.glob("*.json")):
        out.extend(Record(**r) for r in json.loads(path.read_text()))
    return out
