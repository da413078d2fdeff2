"""The config schema types: ``Key`` (one key: type, default, units, range, doc) and ``Section``.

Scene kinds declare their sections with these; ``bedload.config`` checks files against them.
This module imports nothing else of the package but its errors, so that any module may
declare a schema without importing the config reader (and through it the scene registry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from bedload.errors import ConfigError


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()
"""Sentinel default of a key that has to be given."""

_TYPE_NAMES = {float: "a number", int: "an integer", str: "a string", bool: "true or false"}
_PLURAL_NAMES = {float: "numbers", int: "integers", str: "strings", bool: "booleans"}

@dataclass(frozen=True)
class Key:
    """One configuration key: its type, default, units, allowed range and documentation.

    ``type`` is ``float``, ``int``, ``str`` or ``bool``; ``length`` makes it a list of that many
    items (``length=-1``: any length). ``low``/``high`` bound numbers (``open_low``/``open_high``
    make the bound strict); ``choices`` restricts strings.
    """

    name: str
    type: type
    default: Any = REQUIRED
    units: str = ""
    doc: str = ""
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    choices: tuple[str, ...] | None = None
    length: int | None = None

    def allowed(self) -> str:
        """Human-readable description of the allowed values."""
        kind = _TYPE_NAMES[self.type]
        if self.length is not None:
            count = "" if self.length < 0 else f"{self.length} "
            kind = f"a list of {count}{_PLURAL_NAMES[self.type]}"
        parts = [kind]
        if self.choices is not None:
            parts = ["one of " + ", ".join(repr(c) for c in self.choices)]
        if self.low is not None:
            parts.append(f"{'>' if self.open_low else '>='} {self.low:g}")
        if self.high is not None:
            parts.append(f"{'<' if self.open_high else '<='} {self.high:g}")
        return " ".join(parts[:1]) + ("" if len(parts) == 1 else " " + " and ".join(parts[1:]))

    def coerce(self, where: str, value: Any) -> Any:
        """Return ``value`` converted to this key's type, or raise a one-line ``ConfigError``."""
        if self.length is not None:
            if not isinstance(value, list) or (self.length >= 0 and len(value) != self.length):
                raise ConfigError(f"{where} = {value!r}: expected {self.allowed()}")
            return tuple(self._scalar(where, v) for v in value)
        return self._scalar(where, value)

    def _scalar(self, where: str, value: Any) -> Any:
        ok = (
            isinstance(value, bool)
            if self.type is bool
            else isinstance(value, (int, float)) and not isinstance(value, bool)
            if self.type is float
            else isinstance(value, int) and not isinstance(value, bool)
            if self.type is int
            else isinstance(value, str)
        )
        if not ok:
            raise ConfigError(f"{where} = {value!r}: expected {self.allowed()}")
        if self.type is float:
            value = float(value)
            if not math.isfinite(value):
                raise ConfigError(f"{where} = {value!r}: expected a finite number")
        if self.choices is not None and value not in self.choices:
            raise ConfigError(f"{where} = {value!r}: expected {self.allowed()}")
        if self.type in (int, float):
            too_low = self.low is not None and (
                value <= self.low if self.open_low else value < self.low
            )
            too_high = self.high is not None and (
                value >= self.high if self.open_high else value > self.high
            )
            if too_low or too_high:
                raise ConfigError(f"{where} = {value!r}: expected {self.allowed()}")
        return value


@dataclass(frozen=True)
class Section:
    """A ``[table]`` of a config file: its keys and what it is for."""

    name: str
    keys: tuple[Key, ...]
    doc: str = ""
    required: bool = False

    def key(self, name: str) -> Key:
        for k in self.keys:
            if k.name == name:
                return k
        raise KeyError(name)
