"""Registry of scene kinds.

A scene kind (``[scene] kind = "..."`` in a config) declares

- the config sections it accepts (``bedload.config.Section`` schemas),
- ``check(config)``: cross-key checks that raise ``ConfigError`` (a box smaller than a grain...),
- ``derive(config)``: the derived numbers of that kind (a settling sphere has no shear rate),
  computed with ``bedload.scaling``, printed by ``bedload info`` and stored in run files;
  ``derived_doc`` describes each as ``"symbol: description"`` (``bedload info`` prints the symbol),
- ``estimate_wall_s(config, benchmarks)`` (optional): ``(seconds, how)`` from the
  ``src/bedload/data/benchmarks`` files (scene name -> file content), or ``None`` without a usable one,
- ``build(config)``: the ``bedload.simulation.Simulation`` that ``bedload run`` executes.

Each kind lives in its own module of this package (``bedload/scenes/<module>.py``) and calls
``register_kind`` at import; ``all_kinds()`` imports every module of the package, so adding a
kind never means editing a shared list.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from bedload.errors import ConfigError, NotAvailableError
from bedload.io.paths import kept_checkpoint_path
from bedload.thread_tuning import default_tuner

if TYPE_CHECKING:
    from bedload.config import Config, Section
    from bedload.simulation import Simulation


def _no_check(config: Config) -> None:
    return None


def _no_derived(config: Config) -> dict[str, float]:
    return {}


@dataclass(frozen=True)
class SceneKind:
    """What a scene kind accepts, derives and builds (see the module docstring)."""

    name: str
    doc: str
    sections: tuple[Section, ...]
    build: Callable[[Config], Simulation] | None = None
    check: Callable[[Config], None] = _no_check
    derive: Callable[[Config], Mapping[str, float]] = _no_derived
    derived_doc: Mapping[str, str] = field(default_factory=dict)
    estimate_wall_s: Callable[[Config, Mapping[str, Any]], tuple[float, str] | None] | None = None
    carry_state: Callable[[Any, dict[str, Any]], None] | None = None
    """Loads another run's checkpointed model state into a model of this kind built on another
    grid (``bedload run --start-from``); None where the kind cannot."""

    def build_simulation(self, config: Config) -> Simulation:
        if self.build is None:
            raise NotAvailableError(
                f"scene kind {self.name!r} has no solver yet; `bedload info` works on it"
            )
        simulation = self.build(config)
        run = config["run"] if "run" in config.sections else {}
        if "threads" in run:
            simulation.thread_tuner = default_tuner(int(run["threads"]))
        if run.get("keep_checkpoints"):
            simulation.keep_checkpoints(list(run["keep_checkpoints"]),
                                        lambda t: kept_checkpoint_path(config, t))
        return simulation


_KINDS: dict[str, SceneKind] = {}
_LOADED = False


def register_kind(kind: SceneKind) -> SceneKind:
    """Add a scene kind to the registry (called by each scene module at import)."""
    if kind.name in _KINDS and _KINDS[kind.name] is not kind:
        raise RuntimeError(f"scene kind {kind.name!r} registered twice")
    _KINDS[kind.name] = kind
    return kind


def all_kinds() -> dict[str, SceneKind]:
    """Every registered scene kind, by name (imports the scene modules on first call)."""
    global _LOADED
    if not _LOADED:
        for info in pkgutil.iter_modules(__path__):
            importlib.import_module(f"{__name__}.{info.name}")
        _LOADED = True
    return dict(sorted(_KINDS.items()))


def get_kind(name: Any) -> SceneKind:
    """The scene kind called ``name``, or a ``ConfigError`` listing the known kinds."""
    kinds = all_kinds()
    if not isinstance(name, str) or name not in kinds:
        raise ConfigError(
            f"scene.kind = {name!r}: unknown scene kind; known kinds: {', '.join(kinds) or 'none'}"
        )
    return kinds[name]
