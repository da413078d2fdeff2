"""Whether a checkpoint may be resumed under a config (``bedload run --resume``, a sweep's
rescheduled case): the same scene kind, and no change of a key that changes the physics unless
the user allows it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from bedload.config import config_values, default_values, physical_changes
from bedload.errors import ConfigError, RunFileError
from bedload.io.checkpoint import checkpoint_attributes

ALLOW_CHANGE_HINT = ("give --allow-config-change to resume anyway; the change is recorded in the "
                     "run file")


def resume_changes(config: Any, config_name: str, checkpoint: str | Path,
                   allow_change: bool = False, hint: str = ALLOW_CHANGE_HINT) -> list[dict[str, Any]]:
    """Refuse a checkpoint of another scene kind, and one whose config differs from ``config``
    (read from ``config_name``) in a key that changes the physics unless ``allow_change``
    (``--allow-config-change``; ``hint`` ends the refusal); the changes allowed, as
    ``{"key", "old", "new", "time"}`` records for the run file."""
    attrs = checkpoint_attributes(checkpoint)
    kind = attrs.get("scene_kind")
    if kind is not None and kind != config.kind:
        raise RunFileError(f"{checkpoint}: checkpoint of a {kind!r} scene; {config_name} "
                           f"describes a {config.kind!r} scene")
    stored = attrs.get("config_values")
    if stored is None:  # a checkpoint written without bedload.build_simulation
        return []
    changes = physical_changes(json.loads(stored), config_values(config), default_values(config.kind))
    if changes and not allow_change:
        key, old, new = changes[0]
        more = f" (and {len(changes) - 1} more)" if len(changes) > 1 else ""
        raise ConfigError(
            f"{config_name}: {key} = {new!r} differs from the checkpoint's {old!r}{more}; "
            f"resuming {checkpoint} would change the physics of the run ({hint})")
    return [{"key": k, "old": o, "new": n, "time": attrs["time"]} for k, o, n in changes]
