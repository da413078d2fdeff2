"""Mutated shipped configs never end in a traceback: ``bedload info`` and the config loading /
check / derive path give exit code 0 or 2 (one line naming the file), and a config they reject
is refused by ``bedload run`` before anything runs.

A seeded generator (``random.Random``) mutates every config under ``configs/``: values replaced by
huge, tiny, negative, infinite, NaN, wrongly typed or string values, keys and sections dropped,
bytes garbled, binary content. Every key of every scene kind's schema is also set to a hostile
value at least once (on the first shipped config of that kind), so a key added later is covered
without editing this file.
"""

from __future__ import annotations

import json
import math
import random
import tomllib
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pytest
from conftest import ROOT

from bedload.cli import main
from bedload.config import load_config
from bedload.errors import ConfigError
from bedload.scenes import all_kinds

SEED = 19
RANDOM_MUTATIONS_PER_CONFIG = 12
CONFIGS = sorted((ROOT / "configs").rglob("*.toml"))

HOSTILE: list[Any] = [
    1e300, -1e300, 1.7e308, -1.7e308, 1e-300, 10**18, 2**63 - 1, -(2**63), -1, 0, 0.5, 2,
    math.inf, -math.inf, math.nan, "x", "", "1e300", True, [], [1e300, 1e300, 1e300],
    [math.inf, 1.0, 1.0], [1, 2], {"a": 1},
]


def toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def toml_text(doc: Mapping[str, Any]) -> str:
    lines = [f"{k} = {toml_value(v)}" for k, v in doc.items() if not isinstance(v, Mapping)]
    for name, table in doc.items():
        if isinstance(table, Mapping):
            lines.append(f"[{name}]")
            lines.extend(f"{k} = {toml_value(v)}" for k, v in table.items())
    return "\n".join(lines) + "\n"


def hostile(rng: random.Random, current: Any) -> Any:
    value = rng.choice(HOSTILE)
    if isinstance(current, list) and current and rng.random() < 0.5:
        # a list key with one hostile element (the list otherwise intact)
        items = list(current)
        items[rng.randrange(len(items))] = rng.choice(HOSTILE[:14])
        return items
    return value


def random_mutation(text: str, rng: random.Random) -> bytes:
    doc = tomllib.loads(text)
    tables = [n for n, t in doc.items() if isinstance(t, Mapping)]
    choice = rng.random()
    if choice < 0.5:
        name = rng.choice(tables)
        if doc[name]:
            key = rng.choice(sorted(doc[name]))
            doc[name][key] = hostile(rng, doc[name][key])
        return toml_text(doc).encode()
    if choice < 0.62:
        name = rng.choice(tables)
        if doc[name]:
            del doc[name][rng.choice(sorted(doc[name]))]
        return toml_text(doc).encode()
    if choice < 0.7:
        del doc[rng.choice(tables)]
        return toml_text(doc).encode()
    data = bytearray(text.encode())
    if choice < 0.85:
        for _ in range(rng.randint(1, 6)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        return bytes(data)
    if choice < 0.93:
        return bytes(data[: rng.randrange(len(data))])
    return bytes(rng.randrange(256) for _ in range(rng.randint(0, 256)))


def schema_mutations(text: str, rng: random.Random) -> Iterator[bytes]:
    """Every key of the config's scene kind set once to a hostile value."""
    doc = tomllib.loads(text)
    kind = all_kinds()[doc["scene"]["kind"]]
    for section in kind.sections:
        for key in section.keys:
            changed = {n: dict(t) if isinstance(t, Mapping) else t for n, t in doc.items()}
            table = changed.setdefault(section.name, {})
            table[key.name] = hostile(rng, table.get(key.name, key.default))
            yield toml_text(changed).encode()


def mutated_configs() -> Iterator[tuple[str, bytes]]:
    rng = random.Random(SEED)
    covered: set[str] = set()
    for path in CONFIGS:
        text = path.read_text()
        name = path.relative_to(ROOT).as_posix()
        kind = tomllib.loads(text)["scene"]["kind"]
        if kind not in covered:
            covered.add(kind)
            for i, data in enumerate(schema_mutations(text, rng)):
                yield f"{name}#key{i}", data
        for i in range(RANDOM_MUTATIONS_PER_CONFIG):
            yield f"{name}#{i}", random_mutation(text, rng)


def test_every_scene_kind_has_a_shipped_config():
    kinds = {tomllib.loads(p.read_text())["scene"]["kind"] for p in CONFIGS}
    assert set(all_kinds()) <= kinds, "a scene kind without a config under configs/ is not mutated"


def one_line(capsys: pytest.CaptureFixture[str]) -> list[str]:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err.strip().splitlines()


def test_mutated_configs_end_in_exit_0_or_one_line_exit_2(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]):
    counts = {"accepted": 0, "rejected": 0}
    for label, data in mutated_configs():
        path = tmp_path / "mutated.toml"
        path.write_bytes(data)
        try:
            config = load_config(path)
        except ConfigError as exc:
            message = str(exc)
            assert "\n" not in message and message.startswith(f"{path}: "), (label, message)
            config = None
        if config is not None:
            for name, value in config.derived.items():
                assert math.isfinite(value), (label, name, value)
        code = main(["info", str(path)])
        lines = one_line(capsys)
        assert code == (0 if config is not None else 2), (label, lines)
        if config is None:
            counts["rejected"] += 1
            assert len(lines) == 1 and str(path) in lines[0], (label, lines)
            # a rejected config is refused by `run` at once, before building anything
            assert main(["run", str(path), "-o", str(tmp_path / "never.h5")]) == 2, label
            assert len(one_line(capsys)) == 1, label
            assert not (tmp_path / "never.h5").exists(), label
        else:
            counts["accepted"] += 1
    # the generator reaches both outcomes (a change that made it reject everything would
    # test nothing about accepted values)
    assert counts["accepted"] > 50 and counts["rejected"] > 300, counts


@pytest.mark.parametrize("setting, key", [
    ("[dem]\ncollision_time = 1e300", "dem.collision_time = 1e+300"),
    ("[dem]\ncollision_time = 1e-300", "dem.collision_time = 1e-300"),
    ("[dem]\nstiffness_ratio = 1.7e308", "dem.stiffness_ratio = 1.7e+308"),
    ("[geometry]\nbox = [1e300, 20.0, 4.0]", "geometry.box = [1e+300, 20.0, 4.0]"),
    ("[grid]\ncells_per_d = 1000000000000000000", "grid.cells_per_d = 1000000000000000000"),
])
def test_values_beyond_float64_name_the_file_and_the_key(write_config, capsys, setting, key):
    path = write_config('[scene]\nkind = "bedload_couette"\n[run]\nt_end = 10.0\n' + setting + "\n")
    assert main(["info", str(path)]) == 2
    (line,) = one_line(capsys)
    assert line.startswith(f"bedload: error: {path}: {key}:"), line


@pytest.mark.parametrize("config", ["configs/demo.toml", "configs/validation/fluid_couette.toml",
                                    "configs/validation/ibm_periodic_array.toml"])
def test_a_t_end_no_clock_reaches_is_refused(tmp_path, capsys, config):
    text = (ROOT / config).read_text()
    doc = tomllib.loads(text)
    doc["run"]["t_end"] = 1.7e308
    path = tmp_path / "forever.toml"
    path.write_text(toml_text(doc))
    assert main(["run", str(path)]) == 2
    (line,) = one_line(capsys)
    assert f"{path}: run.t_end = 1.7e+308" in line, line


def test_binary_config_is_one_line(tmp_path, capsys):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"[scene]\nkind = \"couette\"\n\xff\xfe\x00garbage")
    assert main(["info", str(path)]) == 2
    (line,) = one_line(capsys)
    assert str(path) in line and "UTF-8" in line


def test_a_grid_larger_than_the_machine_is_refused_before_building(tmp_path, capsys):
    # 8e12 cells: representable, but more memory than any machine running the tests has
    doc = tomllib.loads((ROOT / "configs/validation/ibm_rotating_sphere.toml").read_text())
    doc["sphere"]["box"] = 2000.0
    path = tmp_path / "huge.toml"
    path.write_text(toml_text(doc))
    assert main(["run", str(path), "-o", str(tmp_path / "huge.h5")]) == 2
    (line,) = one_line(capsys)
    assert str(path) in line and "GiB" in line
