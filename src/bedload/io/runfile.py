"""Run files (HDF5): the contract between the solver and every later stage (``docs/hdf5.md``).

Writing (``RunWriter``). The layout is declared when the file is created: static datasets
(``particles/diameter``, ``particles/mobile``, ``planes/y``...), snapshot datasets
(name -> per-snapshot shape and dtype, stacked along a leading time axis, times in
``/snapshots/t``), ragged per-snapshot tables (contact lists: ``contacts/pairs`` with
``contacts/offsets``), optional 3-D fields (own times in ``/fields/t``) and the names of the time
series (``/series/t``, ``/series/<name>``). Every dataset exists from the start, resizable along
time, and the file is switched to SWMR mode (``libver="latest"``). Each append writes the data,
flushes, then extends the time axis and flushes again, so a time entry is only ever visible
once its data are on disk: a writer killed with SIGKILL leaves a file that opens (as a SWMR
reader, see ``bedload.io.hdf5``) and holds every snapshot whose append returned. The file is
created under a temporary name and renamed once its layout is on disk. Series rows are
buffered and written at every snapshot, every ``SERIES_BUFFER`` rows, and on ``flush``.

``RunWriter.resume(path, time)`` reopens a run for appending after a restart from a checkpoint
at ``time``: it copies the file, dropping every row later than ``time`` (the restarted run
recomputes them bit for bit), and renames the copy over the original.

Reading (``open_run`` -> ``RunFile``). Counts are those of complete entries: a snapshot exists
when its time and every snapshot dataset have a row for it.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from bedload.errors import RunFileError
from bedload.io.hdf5 import describe, open_hdf5
from bedload.io.provenance import provenance

FORMAT = "bedload-run"
SCHEMA_VERSION = 1
SERIES_BUFFER = 512
CHUNK_BYTES = 1 << 16

Shape = tuple[int, ...]
Layout = Mapping[str, tuple[Sequence[int], Any]]
"""name -> (shape of one entry, dtype)."""


def run_attributes(config: Any) -> dict[str, Any]:
    """Root attributes a run of ``config`` (``bedload.config.Config``) carries."""
    return {
        "scene_kind": config.kind,
        "config_text": config.text,
        "config_path": config.path or "",
        "seed": int(config["run"]["seed"]) if "seed" in config["run"] else -1,
    }


def _attrs(values: Mapping[str, Any]) -> dict[str, Any]:
    """HDF5-storable attributes: sequences become arrays, unset (None) values are left out."""
    return {
        k: np.asarray(v) if isinstance(v, (list, tuple)) else v
        for k, v in values.items()
        if v is not None
    }


def _chunks(shape: Shape, dtype: Any) -> Shape:
    # HDF5 chunks need positive sizes: an empty axis (a scene with no grains) gets chunk 1.
    row = max(1, math.prod(shape) * np.dtype(dtype).itemsize)
    return (max(1, CHUNK_BYTES // row), *(max(1, n) for n in shape))


class RunWriter:
    """Appends series, snapshots and fields to a run file; see the module docstring."""

    def __init__(self, file: h5py.File, path: Path, layout: Mapping[str, Any]):
        self._file = file
        self.path = path
        self._layout = layout
        self._series_rows: list[tuple[float, Mapping[str, float]]] = []

    # -- creation -------------------------------------------------------------------------
    @classmethod
    def create(
        cls,
        path: str | Path,
        *,
        attrs: Mapping[str, Any],
        scales: Mapping[str, Any],
        geometry: Mapping[str, Any],
        derived: Mapping[str, float] | None = None,
        static: Mapping[str, np.ndarray] | None = None,
        snapshots: Layout | None = None,
        ragged: Mapping[str, Layout] | None = None,
        fields: Layout | None = None,
        series: Iterable[str] = (),
    ) -> RunWriter:
        """Create a run file with its whole layout (overwrites ``path``)."""
        path = Path(path)
        layout = {
            "static": sorted(static or {}),
            "snapshots": {n: [list(s), np.dtype(t).str] for n, (s, t) in (snapshots or {}).items()},
            "ragged": {
                g: {n: [list(s), np.dtype(t).str] for n, (s, t) in cols.items()}
                for g, cols in (ragged or {}).items()
            },
            "fields": {n: [list(s), np.dtype(t).str] for n, (s, t) in (fields or {}).items()},
            "series": list(series),
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.creating-{os.getpid()}")
        f = h5py.File(tmp, "w", libver="latest")
        try:
            f.attrs.update(_attrs({**provenance(), **attrs}))
            f.attrs["format"] = FORMAT
            f.attrs["schema_version"] = SCHEMA_VERSION
            f.attrs["layout"] = json.dumps(layout)
            for group, values in (("scales", scales), ("geometry", geometry),
                                  ("derived", derived or {})):
                g = f.create_group(group)
                g.attrs.update(_attrs(values))
            for name, array in (static or {}).items():
                f.create_dataset(name, data=np.asarray(array))
            _create_timed(f, "snapshots/t", (), "f8")
            for name, (shape, dtype) in layout["snapshots"].items():
                _create_timed(f, name, tuple(shape), dtype)
            for group, cols in layout["ragged"].items():
                f.create_dataset(f"{group}/offsets", data=np.zeros(1, np.int64),
                                 maxshape=(None,), chunks=(4096,))
                for name, (shape, dtype) in cols.items():
                    _create_timed(f, f"{group}/{name}", tuple(shape), dtype)
            _create_timed(f, "fields/t", (), "f8")
            for name, (shape, dtype) in layout["fields"].items():
                _create_timed(f, f"fields/{name}", tuple(shape), dtype)
            for name in ["t", *layout["series"]]:
                _create_timed(f, f"series/{name}", (), "f8")
            f.swmr_mode = True
            f.flush()
            os.replace(tmp, path)
        except BaseException:
            f.close()
            tmp.unlink(missing_ok=True)
            raise
        return cls(f, path, layout)

    @classmethod
    def resume(cls, path: str | Path, time: float,
               config_changes: Sequence[Mapping[str, Any]] = ()) -> RunWriter:
        """Reopen ``path`` for appending, dropping every entry later than ``time``;
        ``config_changes`` (``{"key", "old", "new", "time"}`` each) are added to the root
        attribute ``config_changes`` (a JSON list; ``config_text`` stays the first run's)."""
        path = Path(path)
        tmp = path.with_name(f".{path.name}.resume-{os.getpid()}")
        with open_run(path) as run:
            layout = run.layout
            keep_snap = int(np.searchsorted(run.snapshot_times, time, side="right"))
            keep_field = int(np.searchsorted(run.field_times, time, side="right"))
            series = run.series
            keep_series = int(np.searchsorted(series["t"], time, side="right"))
            attrs = dict(run.attrs)
            for key in ("format", "schema_version", "layout"):
                attrs.pop(key, None)
            attrs["resumed_at"] = float(time)
            if config_changes:
                earlier = json.loads(attrs.get("config_changes", "[]"))
                attrs["config_changes"] = json.dumps([*earlier, *map(dict, config_changes)])
            writer = cls.create(
                tmp, attrs=attrs, scales=run.scales, geometry=run.geometry, derived=run.derived,
                static={n: run.dataset(n)[()] for n in layout["static"]},
                snapshots={n: (tuple(s), t) for n, (s, t) in layout["snapshots"].items()},
                ragged={g: {n: (tuple(s), t) for n, (s, t) in c.items()}
                        for g, c in layout["ragged"].items()},
                fields={n: (tuple(s), t) for n, (s, t) in layout["fields"].items()},
                series=layout["series"],
            )
            try:
                f = writer._file
                _extend(f["snapshots/t"], run.snapshot_times[:keep_snap])
                for name in layout["snapshots"]:
                    _extend(f[name], run.dataset(name)[:keep_snap])
                for group, cols in layout["ragged"].items():
                    offsets = run.dataset(f"{group}/offsets")[: keep_snap + 1]
                    f[f"{group}/offsets"].resize((len(offsets),))
                    f[f"{group}/offsets"][:] = offsets
                    for name in cols:
                        _extend(f[f"{group}/{name}"], run.dataset(f"{group}/{name}")[: offsets[-1]])
                _extend(f["fields/t"], run.field_times[:keep_field])
                for name in layout["fields"]:
                    _extend(f[f"fields/{name}"], run.dataset(f"fields/{name}")[:keep_field])
                for name, values in series.items():
                    _extend(f[f"series/{name}"], values[:keep_series])
                writer.close()
            except BaseException:
                writer.close()
                tmp.unlink(missing_ok=True)
                raise
        os.replace(tmp, path)
        f = h5py.File(path, "a", libver="latest")
        f.swmr_mode = True
        return cls(f, path, layout)

    # -- appending ------------------------------------------------------------------------
    def append_series(self, time: float, values: Mapping[str, float]) -> None:
        """Buffer one row of the time series (every declared name, nothing else)."""
        _same_names("series", self._layout["series"], values)
        self._series_rows.append((float(time), values))
        if len(self._series_rows) >= SERIES_BUFFER:
            self._write_series()
            self._file.flush()

    def append_snapshot(self, time: float, data: Mapping[str, np.ndarray]) -> None:
        """Write one snapshot: every snapshot dataset and ragged column; durable on return."""
        ragged_names = [f"{g}/{n}" for g, cols in self._layout["ragged"].items() for n in cols]
        _same_names("snapshot", [*self._layout["snapshots"], *ragged_names], data)
        f = self._file
        self._write_series()
        for name in self._layout["snapshots"]:
            _append_row(f[name], data[name])
        for group, cols in self._layout["ragged"].items():
            lengths = {len(data[f"{group}/{n}"]) for n in cols}
            if len(lengths) != 1:
                raise ValueError(f"ragged columns of {group!r} have different lengths {lengths}")
            for name in cols:
                _extend(f[f"{group}/{name}"], np.asarray(data[f"{group}/{name}"]))
            offsets = f[f"{group}/offsets"]
            _extend(offsets, np.array([offsets[-1] + lengths.pop()], np.int64))
        f.flush()
        _extend(f["snapshots/t"], np.array([time], np.float64))
        f.flush()

    def append_fields(self, time: float, data: Mapping[str, np.ndarray]) -> None:
        """Write one set of 3-D fields (every declared field); durable on return."""
        _same_names("fields", self._layout["fields"], data)
        f = self._file
        for name in self._layout["fields"]:
            _append_row(f[f"fields/{name}"], data[name])
        f.flush()
        _extend(f["fields/t"], np.array([time], np.float64))
        f.flush()

    @property
    def layout(self) -> dict[str, Any]:
        """The declared layout (static, snapshots, ragged, fields, series)."""
        return self._layout

    @property
    def field_times(self) -> np.ndarray:
        """Times of the field outputs written so far."""
        return self._file["fields/t"][()]

    def flush(self) -> None:
        """Write buffered series rows and flush everything to disk."""
        self._write_series()
        self._file.flush()

    def close(self) -> None:
        if self._file.id.valid:
            self.flush()
            self._file.close()

    def __enter__(self) -> RunWriter:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _write_series(self) -> None:
        if not self._series_rows:
            return
        f = self._file
        rows, self._series_rows = self._series_rows, []
        for name in self._layout["series"]:
            _extend(f[f"series/{name}"], np.array([r[name] for _, r in rows], np.float64))
        f.flush()
        _extend(f["series/t"], np.array([t for t, _ in rows], np.float64))


def _create_timed(f: h5py.File, name: str, shape: Shape, dtype: Any) -> None:
    # An empty axis must be extendable for its chunk of 1 to fit within the maximum shape.
    maxshape = (None, *(n if n > 0 else None for n in shape))
    f.create_dataset(name, shape=(0, *shape), maxshape=maxshape, dtype=dtype,
                     chunks=_chunks(shape, dtype))


def _extend(dataset: h5py.Dataset, rows: np.ndarray) -> None:
    if len(rows) == 0:
        return
    n = dataset.shape[0]
    dataset.resize(n + len(rows), axis=0)
    dataset[n:] = rows


def _append_row(dataset: h5py.Dataset, row: np.ndarray) -> None:
    row = np.asarray(row)
    if row.shape != dataset.shape[1:]:
        raise ValueError(f"{dataset.name}: got shape {row.shape}, declared {dataset.shape[1:]}")
    _extend(dataset, row[np.newaxis])


def _same_names(what: str, declared: Iterable[str], given: Mapping[str, Any]) -> None:
    declared, names = set(declared), set(given)
    if declared != names:
        raise ValueError(
            f"{what} names differ from the declared layout: missing {sorted(declared - names)}, "
            f"unknown {sorted(names - declared)}"
        )


def _plain(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


class RunFile:
    """A run file opened for reading (use ``open_run``); a context manager."""

    def __init__(self, file: h5py.File, path: Path):
        self._file = file
        self.path = path
        try:
            self.layout: dict[str, Any] = json.loads(file.attrs["layout"])
        except (KeyError, ValueError):
            raise RunFileError(f"{path}: run file without a readable layout attribute") from None

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> RunFile:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @property
    def attrs(self) -> dict[str, Any]:
        """Root attributes (provenance, config text, scene kind...)."""
        return {k: _plain(v) for k, v in self._file.attrs.items()}

    @property
    def config_text(self) -> str:
        return str(self.attrs.get("config_text", ""))

    def _group_attrs(self, name: str) -> dict[str, Any]:
        if name not in self._file:
            return {}
        return {k: _plain(v) for k, v in self._file[name].attrs.items()}

    @property
    def scales(self) -> dict[str, Any]:
        return self._group_attrs("scales")

    @property
    def geometry(self) -> dict[str, Any]:
        return self._group_attrs("geometry")

    @property
    def derived(self) -> dict[str, Any]:
        return self._group_attrs("derived")

    def dataset(self, name: str) -> h5py.Dataset:
        """The h5py dataset ``name`` for lazy slicing (snapshot datasets may hold one
        incomplete trailing row after a crash: slice them with ``[:snapshot_count]``)."""
        if name not in self._file:
            raise RunFileError(f"{self.path}: no dataset {name!r}")
        return self._file[name]

    def _timed_count(self, time_name: str, names: Iterable[str]) -> int:
        return min([self._file[time_name].shape[0], *(self._file[n].shape[0] for n in names)])

    @property
    def snapshot_count(self) -> int:
        names = list(self.layout["snapshots"])
        count = self._timed_count("snapshots/t", names)
        for group, cols in self.layout["ragged"].items():
            offsets = self._file[f"{group}/offsets"]
            count = min(count, offsets.shape[0] - 1)
            if count > 0:
                stored = min(self._file[f"{group}/{n}"].shape[0] for n in cols)
                while count > 0 and offsets[count] > stored:
                    count -= 1
        return count

    @property
    def snapshot_times(self) -> np.ndarray:
        return self._file["snapshots/t"][: self.snapshot_count]

    def snapshot_layout(self) -> dict[str, Shape]:
        """Snapshot dataset name -> shape of one snapshot (ragged: (rows, ...))."""
        out = {n: tuple(s) for n, (s, _) in self.layout["snapshots"].items()}
        for group, cols in self.layout["ragged"].items():
            out.update({f"{group}/{n}": ("rows", *s) for n, (s, _) in cols.items()})
        return out

    def snapshot(self, index: int) -> dict[str, np.ndarray]:
        """Every snapshot dataset at snapshot ``index`` (negative counts from the end)."""
        count = self.snapshot_count
        if not -count <= index < count:
            raise IndexError(f"snapshot {index} out of range ({count} snapshots)")
        index %= count
        out = {"t": np.float64(self._file["snapshots/t"][index])}
        for name in self.layout["snapshots"]:
            out[name] = self._file[name][index]
        for group, cols in self.layout["ragged"].items():
            lo, hi = self._file[f"{group}/offsets"][index: index + 2]
            for name in cols:
                out[f"{group}/{name}"] = self._file[f"{group}/{name}"][lo:hi]
        return out

    @property
    def static(self) -> dict[str, np.ndarray]:
        """Datasets that do not change in time (diameters, mobile flags, plane heights)."""
        return {n: self._file[n][()] for n in self.layout["static"]}

    @property
    def series(self) -> dict[str, np.ndarray]:
        """Time series: ``t`` and every declared name, trimmed to complete rows."""
        names = ["t", *self.layout["series"]]
        count = self._timed_count("series/t", [f"series/{n}" for n in names])
        return {n: self._file[f"series/{n}"][:count] for n in names}

    @property
    def field_times(self) -> np.ndarray:
        names = [f"fields/{n}" for n in self.layout["fields"]]
        return self._file["fields/t"][: self._timed_count("fields/t", names)]

    def field_layout(self) -> dict[str, Shape]:
        return {n: tuple(s) for n, (s, _) in self.layout["fields"].items()}

    def fields(self, index: int) -> dict[str, np.ndarray]:
        """Every 3-D field at field output ``index``."""
        count = len(self.field_times)
        if not -count <= index < count:
            raise IndexError(f"field output {index} out of range ({count} outputs)")
        return {n: self._file[f"fields/{n}"][index % count] for n in self.layout["fields"]}


def open_run(path: str | Path) -> RunFile:
    """Open a run file for reading; ``RunFileError`` (one line) if it is missing, truncated,
    corrupt, not HDF5, not a bedload run file, or of a newer schema."""
    path = Path(path)
    f = open_hdf5(path, "run file")
    try:
        fmt = _plain(f.attrs.get("format"))
        if fmt != FORMAT:
            raise RunFileError(f"{path}: {describe(f)}, not a bedload run file")
        version = int(f.attrs.get("schema_version", -1))
        if version > SCHEMA_VERSION or version < 1:
            raise RunFileError(
                f"{path}: run-file schema version {version}; this bedload reads versions 1 to "
                f"{SCHEMA_VERSION}"
            )
        return RunFile(f, path)
    except BaseException:
        f.close()
        raise
