"""Output paths: those of the commands, checked before anything is computed, so that a bad ``-o``
is one line and an existing result is never replaced without ``--overwrite``; and the
checkpoints a run writes beside its ``[run] output`` (every scene kind)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from bedload.errors import BedloadError

if TYPE_CHECKING:
    from bedload.config import Config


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


def checkpointing(config: Config) -> dict[str, Any]:
    """``Simulation`` keyword arguments for ``[run] checkpoint_interval``: checkpoints next to the
    output, ``<output without .h5>.chk.h5`` (every scene kind)."""
    run = config["run"]
    if not run.get("checkpoint_interval"):  # 0 or a scene without checkpoints
        return {}
    return {"checkpoint_path": output_stem(config) + ".chk.h5",
            "checkpoint_interval": run["checkpoint_interval"]}


def output_stem(config: Config) -> str:
    """``[run] output`` without ``.h5``: checkpoints and kept checkpoints are named from it."""
    output = str(config["run"]["output"])
    return output[:-3] if output.endswith(".h5") else output


def kept_checkpoint_path(config: Config, time: float) -> Path:
    """Where ``[run] keep_checkpoints`` keeps the checkpoint of ``time``: ``<output>.t<T>.chk.h5``."""
    return Path(f"{output_stem(config)}.t{time:g}.chk.h5")
