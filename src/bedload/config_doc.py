"""``docs/config.md``, generated from the schemas of every registered scene kind.

Regenerate with ``python scripts/gen_config_doc.py``; a test fails when the committed file
differs from ``config_doc()``.
"""

from __future__ import annotations

from pathlib import Path

from bedload.config import SCENE_SECTION
from bedload.reporting import GENERATED, cell, markdown_table
from bedload.scenes import all_kinds
from bedload.schema import REQUIRED, Key, Section


def _default(key: Key) -> str:
    if key.default is REQUIRED:
        return "**required**"
    if key.default is None:
        return "unset"
    if isinstance(key.default, bool):
        return "`true`" if key.default else "`false`"
    if isinstance(key.default, str):
        return f'`"{key.default}"`'
    return f"`{cell(key.default)}`"


def _type(key: Key) -> str:
    name = {float: "float", int: "int", str: "string", bool: "bool"}[key.type]
    if key.length is not None:
        return f"{name}[{key.length if key.length >= 0 else ''}]"
    return name


def section_doc(section: Section) -> str:
    rows = [(f"`{k.name}`", _type(k), _default(k), k.units or "-", k.allowed(), k.doc)
            for k in section.keys]
    head = f"### [{section.name}]" + (" (required)" if section.required else "")
    return "\n\n".join([head, section.doc, markdown_table(
        ["key", "type", "default", "units", "allowed", "meaning"], rows)])


def config_doc() -> str:
    """The whole reference: the [scene] section, then every kind's sections and derived numbers."""
    parts = [
        "# Configuration reference",
        GENERATED.format(command="python scripts/gen_config_doc.py")
        + " It lists every key of every scene kind, from the schemas in `src/bedload/scenes/`.",
        "A config is a TOML file whose `[scene] kind` picks the scene kind; unknown sections or "
        "keys, wrong types, missing required keys and values outside the allowed range are "
        "errors (one line naming the key, exit code 2). `bedload info CONFIG` prints the values "
        "and the derived numbers.",
        "## Every kind",
        section_doc(SCENE_SECTION),
    ]
    for name, kind in all_kinds().items():
        parts += [f"## Scene kind `{name}`", kind.doc + "."]
        parts += [section_doc(s) for s in kind.sections]
        if kind.derived_doc:
            rows = []
            for key, text in kind.derived_doc.items():
                symbol, _, meaning = text.partition(": ")
                rows.append((f"`{key}`", symbol, meaning))
            parts += ["### Derived numbers (`bedload info`, run-file group `/derived`)",
                      markdown_table(["name", "symbol", "meaning"], rows)]
    return "\n\n".join(parts) + "\n"


def write_config_doc(path: Path) -> Path:
    path.write_text(config_doc())
    return path
