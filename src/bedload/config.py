"""TOML configuration files → validated, typed, immutable ``Config`` objects.

A config file names its scene kind in ``[scene] kind = "..."``. Each scene kind (see
``bedload.scenes``) declares the sections and keys it accepts as ``Section``/``Key`` schemas;
this module checks a file against that schema and turns every problem into one
``ConfigError`` line that names the key, the value and what is allowed.

Nothing is read at import time: a config is passed around, never looked up globally.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from bedload.errors import ConfigError
from bedload.machine import cell_count_problem, grid_size_problem
from bedload.scenes import get_kind
from bedload.schema import REQUIRED, Key, Section

CLOCK_STEPS = 2**52
"""Most time steps a run may need: beyond 2**53 steps of Δt, t + Δt rounds back to t in float64
and the run loop could never reach t_end."""


def check_machine(config: Config) -> None:
    """Refuse a config whose grid does not fit in this machine's memory (``bedload run`` asks
    before it builds anything; ``bedload info`` does not, so a config for a larger machine can
    be inspected anywhere)."""
    cells = config.derived.get("cells")
    problem = None if cells is None else grid_size_problem(cells)
    if problem is not None:
        raise ConfigError(f"{config.path or 'config'}: {problem}")


class ConfigSection(Mapping[str, Any]):
    """The validated values of one section; read-only, by item or by attribute."""

    def __init__(self, name: str, values: Mapping[str, Any]):
        self._name = name
        self._values = MappingProxyType(dict(values))

    def __getitem__(self, key: str) -> Any:
        return self._values[key]

    def __getattr__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            raise AttributeError(f"config section [{self._name}] has no key {key!r}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"ConfigSection({self._name!r}, {dict(self._values)!r})"


@dataclass(frozen=True)
class Config:
    """A validated configuration: scene kind, sections, derived numbers and the source text."""

    kind: str
    sections: Mapping[str, ConfigSection]
    text: str = ""
    path: str | None = None
    derived: Mapping[str, float] = field(default_factory=dict)

    def __getitem__(self, section: str) -> ConfigSection:
        return self.sections[section]

    def __getattr__(self, section: str) -> ConfigSection:
        sections = object.__getattribute__(self, "sections")
        try:
            return sections[section]
        except KeyError:
            raise AttributeError(f"config has no section [{section}]") from None

    def replace(self, **changes: Mapping[str, Any]) -> Config:
        """Return a copy with some keys changed, e.g. ``cfg.replace(grid={"cells_per_d": 5})``.

        The result is validated again, so a changed value must still be allowed.
        """
        raw = {
            name: {k: list(v) if isinstance(v, tuple) else v for k, v in sec.items() if v is not None}
            for name, sec in self.sections.items()
        }
        for name, values in changes.items():
            raw.setdefault(name, {}).update(values)
        return from_dict(raw, text=self.text, path=self.path)


SCENE_SECTION = Section(
    "scene",
    (
        Key("kind", str, doc="scene kind; `bedload info --kinds` lists them"),
        Key("description", str, "", doc="free text, copied into run files"),
    ),
    doc="What is simulated.",
    required=True,
)


RESUME_HARMLESS = frozenset({
    "scene.description", "run.t_end", "run.threads", "run.output", "run.snapshot_interval",
    "run.series_interval", "run.fields_interval", "run.checkpoint_interval",
    "run.keep_checkpoints",
})
"""Keys a resumed run may change without ``--allow-config-change``: where it stops, where and
how often it writes, how many threads it uses. Every other key (cfl, dt_max and seed too) can
change the computed state."""


def config_values(config: Config) -> dict[str, Any]:
    """Every key of ``config`` as ``"section.key" -> value`` (lists for list keys; JSON-able)."""
    return {f"{name}.{key}": list(value) if isinstance(value, tuple) else value
            for name, section in config.sections.items() for key, value in section.items()}


def physical_changes(old: Mapping[str, Any], new: Mapping[str, Any],
                     defaults: Mapping[str, Any] | None = None) -> list[tuple[str, Any, Any]]:
    """``(key, old, new)`` for every key outside ``RESUME_HARMLESS`` whose value differs between
    two ``config_values`` (a key missing on one side counts as ``None``), in ``new``'s order.
    A key missing from ``old`` whose new value is its entry in ``defaults`` (``default_values``)
    is no change: the schema gained it since ``old`` was written, and a new key's default is the
    behaviour from before it existed."""
    defaults = defaults or {}
    keys = [*new, *(k for k in old if k not in new)]
    return [(k, old.get(k), new.get(k)) for k in keys
            if k not in RESUME_HARMLESS and old.get(k) != new.get(k)
            and not (k not in old and k in defaults and new.get(k) == defaults[k])]


def default_values(kind: str) -> dict[str, Any]:
    """The schema default of every key of scene kind ``kind``, keyed as ``config_values``."""
    sections = (SCENE_SECTION, *get_kind(kind).sections)
    return {f"{s.name}.{k.name}": list(k.default) if isinstance(k.default, tuple) else k.default
            for s in sections for k in s.keys}


def from_dict(raw: Mapping[str, Any], text: str = "", path: str | None = None) -> Config:
    """Validate a parsed TOML document against the schema of its scene kind; every
    ``ConfigError`` names the file (``path``) and the key."""
    where = path or "config"
    try:
        return _from_dict(raw, text, path, where, attribute=True)
    except ConfigError as exc:
        message = str(exc)
        if message.startswith(f"{where}: "):
            raise
        raise ConfigError(f"{where}: {message}") from None


def _from_dict(raw: Mapping[str, Any], text: str, path: str | None, where: str,
               attribute: bool) -> Config:

    scene = raw.get("scene")
    if not isinstance(scene, Mapping) or "kind" not in scene:
        raise ConfigError(f"{where}: missing [scene] kind = \"...\" (run `bedload info --kinds`)")
    kind = get_kind(scene["kind"])
    schema = {s.name: s for s in (SCENE_SECTION, *kind.sections)}
    for name, table in raw.items():
        if name not in schema:
            raise ConfigError(
                f"{where}: unknown section [{name}] for scene kind {kind.name!r}; "
                f"allowed: {', '.join('[' + s + ']' for s in schema)}"
            )
        if not isinstance(table, Mapping):
            raise ConfigError(f"{where}: {name} must be a [table], got {table!r}")
    sections: dict[str, ConfigSection] = {}
    for name, section in schema.items():
        table = raw.get(name, {})
        if section.required and name not in raw:
            raise ConfigError(f"{where}: missing section [{name}]")
        known = {k.name for k in section.keys}
        for key in table:
            if key not in known:
                close = _closest(key, known)
                hint = f" (did you mean {close!r}?)" if close else ""
                raise ConfigError(
                    f"{where}: unknown key {name}.{key}{hint}; allowed in [{name}]: "
                    f"{', '.join(sorted(known))}"
                )
        values = {}
        for k in section.keys:
            if k.name in table:
                values[k.name] = k.coerce(f"{name}.{k.name}", table[k.name])
            elif k.default is REQUIRED:
                raise ConfigError(
                    f"{where}: missing required key {name}.{k.name} ({k.allowed()}"
                    f"{', ' + k.units if k.units else ''})"
                )
            else:
                values[k.name] = k.default
        sections[name] = ConfigSection(name, values)
    config = Config(kind=kind.name, sections=MappingProxyType(sections), text=text, path=path)
    problem = _derive_problem(kind, config)
    if isinstance(problem, str):
        culprit = _culprit(kind, raw, problem) if attribute else ""
        raise ConfigError(f"{where}: {culprit}{problem}")
    return Config(kind.name, config.sections, text, path, MappingProxyType(problem))


def _derive_problem(kind: Any, config: Config) -> dict[str, float] | str:
    """The derived numbers of ``config``, or one line saying why they cannot be used: an
    arithmetic failure in the kind's check/derive, a number float64 cannot hold, or a size no
    machine can hold. Values allowed key by key can still combine into such numbers
    (``dem.stiffness_ratio = 1.7e308`` makes k_t infinite), and nothing may start with them."""
    try:
        kind.check(config)
        derived = {name: value for name, value in kind.derive(config).items()}
    except (ArithmeticError, ValueError) as exc:
        return f"the derived numbers cannot be computed ({type(exc).__name__}: {exc})"
    for name, value in derived.items():
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if number and not math.isfinite(value):
            symbol = kind.derived_doc.get(name, name).partition(": ")[0]
            return f"derived number {name} ({symbol}) = {value!r} is not finite"
    cells = derived.get("cells")
    if cells is not None and (problem := cell_count_problem(cells)) is not None:
        return problem
    steps = derived.get("dem_steps")
    if steps is not None and steps > CLOCK_STEPS:
        return f"{steps:.3g} DEM steps to t_end; allowed: at most 2**52 (a float64 clock)"
    run = config.sections.get("run")
    if run is not None and "t_end" in run and "dt_max" in run:
        steps = run["t_end"] / run["dt_max"]
        if steps > CLOCK_STEPS:
            return (f"run.t_end = {run['t_end']!r}: at least t_end/dt_max = {steps:.3g} time steps;"
                    " allowed: at most 2**52 (a float64 clock)")
    return derived


def _culprit(kind: Any, raw: Mapping[str, Any], problem: str) -> str:
    """``"section.key = value: "`` for the given key whose value causes ``problem``: the first,
    most extreme value first, that when put back to its default (1 for a required number) gives a
    config whose derived numbers are sound; ``""`` when no single key does."""
    if problem.startswith("run.t_end = "):
        return ""
    candidates = []
    for section in kind.sections:
        table = raw.get(section.name, {})
        for key in section.keys:
            value = table.get(key.name)
            numbers = value if isinstance(value, list) else [value]
            numbers = [abs(float(v)) for v in numbers
                       if isinstance(v, (int, float)) and not isinstance(v, bool)]
            if numbers:
                size = max(abs(math.log10(v)) if 0 < v < math.inf else math.inf for v in numbers)
                candidates.append((size, section, key))
    candidates.sort(key=lambda c: -c[0])
    for _, section, key in candidates:
        default = key.default
        if default is REQUIRED:
            if key.type not in (int, float) or key.length is not None:
                continue
            default = key.type(1)
        changed = {name: dict(table) for name, table in raw.items()}
        changed.setdefault(section.name, {})
        changed[section.name].pop(key.name, None)
        if key.default is REQUIRED:
            changed[section.name][key.name] = default
        try:
            _from_dict(changed, "", None, "config", attribute=False)
        except ConfigError:
            continue
        return f"{section.name}.{key.name} = {raw[section.name][key.name]!r}: "
    return ""


def load_config(path: str | Path) -> Config:
    """Read, parse and validate a TOML config file."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such config file") from None
    except IsADirectoryError:
        raise ConfigError(f"{p}: is a folder, not a config file") from None
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read ({exc.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        # TOML is UTF-8 text; anything else is a binary or mis-encoded file
        raise ConfigError(
            f"{p}: not a TOML config file (not UTF-8 text: byte 0x{data[exc.start]:02x} at "
            f"offset {exc.start})"
        ) from None
    return loads_config(text, path=str(p))


def loads_config(text: str, path: str | None = None) -> Config:
    """Parse and validate config text (``path`` is only used in messages)."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path or 'config'}: not valid TOML ({exc})") from None
    return from_dict(raw, text=text, path=path)


def _closest(name: str, candidates: set[str]) -> str | None:
    import difflib

    match = difflib.get_close_matches(name, sorted(candidates), n=1, cutoff=0.6)
    return match[0] if match else None

