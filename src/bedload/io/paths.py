"""Output paths of the commands: checked before anything is computed, so that a bad ``-o`` is one
line and an existing result is never replaced without ``--overwrite``."""

from __future__ import annotations

from pathlib import Path

from bedload.errors import BedloadError


def output_path(path: str | Path, what: str, overwrite: bool) -> Path:
    """``path`` if the ``what`` ("run file", "fits file") may be written there; else a one-line
    ``BedloadError``: a folder, a parent that is a file, or an existing file without
    ``overwrite``."""
    path = Path(path)
    if path.is_dir():
        raise BedloadError(f"{path}: is a folder; give a file name for the {what}")
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            raise BedloadError(f"{path}: {parent} is a file, not a folder")
    if path.exists() and not overwrite:
        raise BedloadError(f"{path}: exists; not overwriting the {what} (give --overwrite to "
                           "replace it)")
    return path
