"""Checkpoints: a versioned, checksummed HDF5 container for a nested dict of arrays and scalars.

``save_checkpoint(path, state)`` writes ``state`` to a temporary file next to ``path``, syncs it
to disk and renames it over ``path``, so a crash leaves either the old or the new checkpoint,
never a half-written one. ``load_checkpoint(path)`` returns the same nested dict, bit for bit:
arrays keep dtype, shape and every byte (NaN payloads included), Python ``float``/``int``/
``bool``/``str``/``None`` and lists/tuples keep their type, integers of any size round-trip
(a numpy ``Generator``'s 128-bit PCG64 state fits), numpy scalars keep their dtype.

Layout (``docs/hdf5.md``): root attributes ``format = "bedload-checkpoint"``,
``checkpoint_version``, ``checksum`` (SHA-256 of every item's path, type, dtype, shape and
bytes, in file order) and the provenance of ``bedload.io.provenance``; a dict is a group, a
leaf is a dataset, each with a ``type`` attribute. Truncated, corrupt, foreign and
newer-version files raise ``RunFileError`` with one line.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from bedload.errors import RunFileError
from bedload.io.hdf5 import describe, open_hdf5
from bedload.io.provenance import provenance

FORMAT = "bedload-checkpoint"
CHECKPOINT_VERSION = 1
_INT64 = np.iinfo(np.int64)


def save_checkpoint(path: str | Path, state: Mapping[str, Any],
                    metadata: Mapping[str, Any] | None = None) -> Path:
    """Write ``state`` (nested dict) atomically to ``path``; ``metadata`` adds root attributes."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    digest = hashlib.sha256()
    try:
        with h5py.File(tmp, "w", track_order=True) as f:
            f.attrs.update({**provenance(), **dict(metadata or {})})
            f.attrs["format"] = FORMAT
            f.attrs["checkpoint_version"] = CHECKPOINT_VERSION
            _write_dict(f, state, "", digest)
            f.attrs["checksum"] = digest.hexdigest()
        _fsync(tmp)
        os.replace(tmp, path)
        _fsync(path.parent)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Read a checkpoint written by ``save_checkpoint`` (``RunFileError`` if it is not sound)."""
    path = Path(path)
    with open_hdf5(path, "checkpoint") as f:
        if f.attrs.get("format") != FORMAT:
            raise RunFileError(f"{path}: {describe(f)}, not a bedload checkpoint")
        version = int(f.attrs.get("checkpoint_version", -1))
        if version != CHECKPOINT_VERSION:
            raise RunFileError(
                f"{path}: checkpoint version {version}, this bedload reads version "
                f"{CHECKPOINT_VERSION}"
            )
        digest = hashlib.sha256()
        try:
            state = _read_dict(f, "", digest)
        except (OSError, KeyError, ValueError) as exc:
            raise RunFileError(f"{path}: corrupt checkpoint ({exc})") from None
        if digest.hexdigest() != f.attrs.get("checksum"):
            raise RunFileError(f"{path}: corrupt checkpoint (checksum mismatch)")
    return state


def checkpoint_attributes(path: str | Path) -> dict[str, Any]:
    """Root attributes of a checkpoint (``scene_kind``, ``config_values`` where the writer gave
    them) and its simulation time, without reading the state."""
    path = Path(path)
    with open_hdf5(path, "checkpoint") as f:
        if f.attrs.get("format") != FORMAT:
            raise RunFileError(f"{path}: {describe(f)}, not a bedload checkpoint")
        attrs = {k: v.decode() if isinstance(v, bytes) else v for k, v in f.attrs.items()}
        try:
            attrs["time"] = float(f["simulation/time"][()])
        except (KeyError, OSError, TypeError, ValueError):
            attrs["time"] = float("nan")
    return attrs


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _hash(digest: Any, where: str, kind: str, array: np.ndarray) -> None:
    digest.update(f"{where}\0{kind}\0{array.dtype.str}\0{array.shape}\0".encode())
    digest.update(np.asarray(array, order="C").tobytes())


def _write_dict(group: h5py.Group, state: Mapping[str, Any], where: str, digest: Any) -> None:
    for key, value in state.items():
        if not isinstance(key, str) or not key or "/" in key or key == ".":
            raise TypeError(f"checkpoint keys must be non-empty strings without '/': {key!r}")
        _write_item(group, key, value, f"{where}/{key}", digest)


def _write_item(group: h5py.Group, key: str, value: Any, where: str, digest: Any) -> None:
    if isinstance(value, Mapping):
        sub = group.create_group(key, track_order=True)
        sub.attrs["type"] = "dict"
        digest.update(f"{where}\0dict\0".encode())
        _write_dict(sub, value, where, digest)
        return
    if isinstance(value, (list, tuple)):
        kind = "list" if isinstance(value, list) else "tuple"
        sub = group.create_group(key, track_order=True)
        sub.attrs["type"] = kind
        digest.update(f"{where}\0{kind}\0{len(value)}\0".encode())
        for i, item in enumerate(value):
            _write_item(sub, str(i), item, f"{where}/{i}", digest)
        return
    kind, array = _leaf(value, where)
    dataset = group.create_dataset(key, data=array)
    dataset.attrs["type"] = kind
    _hash(digest, where, kind, array)


def _leaf(value: Any, where: str) -> tuple[str, np.ndarray]:
    if value is None:
        return "none", np.zeros(0, dtype=np.uint8)
    if isinstance(value, bool):
        return "bool", np.array(value, dtype=np.bool_)
    if isinstance(value, int):
        if _INT64.min <= value <= _INT64.max:
            return "int", np.array(value, dtype=np.int64)
        return "bigint", np.frombuffer(str(value).encode(), dtype=np.uint8)
    if isinstance(value, float):
        return "float", np.array(value, dtype=np.float64)
    if isinstance(value, str):
        return "str", np.frombuffer(value.encode("utf-8"), dtype=np.uint8)
    if isinstance(value, np.generic):
        value = np.asarray(value)
        kind = "numpy_scalar"
    elif isinstance(value, np.ndarray):
        kind = "ndarray"
    else:
        raise TypeError(f"cannot checkpoint {where}: unsupported type {type(value).__name__}")
    if value.dtype.kind not in "biufc":
        raise TypeError(f"cannot checkpoint {where}: unsupported dtype {value.dtype}")
    return kind, np.asarray(value, order="C")


def _read_dict(group: h5py.Group, where: str, digest: Any) -> dict[str, Any]:
    return {key: _read_item(item, f"{where}/{key}", digest) for key, item in group.items()}


def _read_item(item: Any, where: str, digest: Any) -> Any:
    kind = item.attrs.get("type")
    if isinstance(item, h5py.Group):
        if kind == "dict":
            digest.update(f"{where}\0dict\0".encode())
            return _read_dict(item, where, digest)
        if kind in ("list", "tuple"):
            digest.update(f"{where}\0{kind}\0{len(item)}\0".encode())
            values = [_read_item(item[str(i)], f"{where}/{i}", digest) for i in range(len(item))]
            return values if kind == "list" else tuple(values)
        raise ValueError(f"group {where} has unknown type {kind!r}")
    array = item[()]
    array = np.asarray(array)
    _hash(digest, where, kind, array)
    if kind == "ndarray":
        return array
    if kind == "numpy_scalar":
        return array[()]
    if kind == "float":
        return float(array)
    if kind == "int":
        return int(array)
    if kind == "bool":
        return bool(array)
    if kind == "bigint":
        return int(array.tobytes().decode())
    if kind == "str":
        return array.tobytes().decode("utf-8")
    if kind == "none":
        return None
    raise ValueError(f"dataset {where} has unknown type {kind!r}")
