"""The ladder's record files (``docs/ladder/<case>.json``, the experiments' record, the summary
that ships with the package): their format names, and reading one back."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from bedload.errors import BedloadError

RECORD_FORMAT = "bedload-ladder-record"

RUNG0_REPEATS = 5
"""Rung 0 is timed as the median of this many solves (each a fraction of a second)."""


def read_record(path: Path, fmt: str = RECORD_FORMAT) -> dict[str, Any]:
    """A ladder record (of format ``fmt``); ``BedloadError`` (one line) if it is not one."""
    try:
        record = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise BedloadError(f"{path}: not a readable ladder record ({exc})") from None
    if not isinstance(record, dict) or record.get("format") != fmt:
        raise BedloadError(f"{path}: not a ladder record (format {fmt!r} expected)")
    return record
