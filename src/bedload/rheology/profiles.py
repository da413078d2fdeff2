"""A thin reader of profiles files (written by ``bedload upscale``) for the rheology stage.

A profiles file holds, at heights ``y``, the variables named in docs/rheology.md (``phi``,
``K``, ``mu_eq_p``, ``eta_eq_f``, ...), the flags ``static`` and ``near_wall``, and the attrs
``Re_p``, ``theta``, ``density_ratio``, ``hg``... It may be an HDF5 file (datasets at the root,
as h5py or xarray/netCDF write them) or an ``xarray.Dataset`` already in memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bedload.errors import RunFileError
from bedload.io.hdf5 import describe, open_hdf5

REQUIRED_ATTRS = ("Re_p", "theta", "density_ratio")
KIND = "bedload-profiles"  # root attribute ``kind`` of the files ``bedload upscale`` writes
FLAGS = ("static", "near_wall")


@dataclass(frozen=True)
class Profiles:
    """Variables of one profiles file as float arrays on ``y`` (flags as bool arrays)."""

    source: str
    y: np.ndarray
    variables: dict[str, np.ndarray]
    attrs: dict[str, Any]

    @property
    def re_p(self) -> float:
        return float(self.attrs["Re_p"])

    @property
    def theta(self) -> float:
        return float(self.attrs["theta"])

    @property
    def density_ratio(self) -> float:
        return float(self.attrs["density_ratio"])

    @property
    def hg(self) -> float | None:
        value = self.attrs.get("hg")
        return None if value is None else float(value)

    def has(self, name: str) -> bool:
        return name in self.variables

    def get(self, name: str, purpose: str = "") -> np.ndarray:
        """The variable ``name``; a RunFileError naming the file and the purpose if absent."""
        if name not in self.variables:
            why = f" (needed by {purpose})" if purpose else ""
            raise RunFileError(f"{self.source}: profiles file has no variable {name!r}{why}")
        return self.variables[name]


def _attr_value(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray) and value.shape == ():
        return value.item()
    if isinstance(value, np.generic):
        return value.item()
    return value


def make_profiles(
    source: str, y: np.ndarray, raw: dict[str, np.ndarray], attrs: dict[str, Any]
) -> Profiles:
    """Checked ``Profiles`` from arrays on ``y`` (arrays of another shape are left out)."""
    kind = _attr_value(attrs.get("kind", KIND))
    if kind != KIND:
        raise RunFileError(f"{source}: not a profiles file (kind {kind!r})")
    missing = [a for a in REQUIRED_ATTRS if a not in attrs]
    if missing:
        raise RunFileError(f"{source}: profiles file lacks attribute(s) {', '.join(missing)}")
    y = np.asarray(y, dtype=np.float64)
    if y.ndim != 1 or y.size < 2 or not np.all(np.diff(y) > 0):
        raise RunFileError(f"{source}: coordinate y must be 1-D and strictly increasing")
    variables: dict[str, np.ndarray] = {}
    for name, values in raw.items():
        values = np.asarray(values)
        if values.shape != y.shape:
            continue  # not a profile on y (e.g. a time series); the rheology does not use it
        variables[name] = values.astype(bool) if name in FLAGS else values.astype(np.float64)
    return Profiles(source, y, variables, {k: _attr_value(v) for k, v in attrs.items()})


def from_dataset(dataset: Any, source: str = "<dataset>") -> Profiles:
    """Profiles from an ``xarray.Dataset`` with coordinate ``y``."""
    if "y" not in dataset.coords and "y" not in dataset.variables:
        raise RunFileError(f"{source}: dataset has no coordinate 'y'")
    raw = {str(k): np.asarray(v.values) for k, v in dataset.variables.items() if k != "y"}
    return make_profiles(source, np.asarray(dataset["y"].values), raw, dict(dataset.attrs))


def read_profiles(path: str | Path) -> Profiles:
    """Read a profiles HDF5 file (root datasets on ``y``, root attrs)."""
    import h5py

    path = Path(path)
    if not path.exists():
        raise RunFileError(f"{path}: no such file")
    with open_hdf5(path, "profiles file") as f:
        if "y" not in f:
            raise RunFileError(f"{path}: {describe(f)}, not a profiles file (no dataset 'y')")
        try:
            raw = {name: f[name][()] for name in f
                   if isinstance(f[name], h5py.Dataset) and name != "y"}
            return make_profiles(str(path), f["y"][()], raw, dict(f.attrs))
        except (OSError, RuntimeError) as exc:
            raise RunFileError(f"{path}: corrupt profiles file ({exc})") from None


def write_profiles(path: str | Path, y: np.ndarray, variables: dict[str, np.ndarray],
                   attrs: dict[str, Any]) -> Path:
    """Write a profiles file in the layout ``read_profiles`` reads (used for synthetic data)."""
    import h5py

    path = Path(path)
    with h5py.File(path, "w") as f:
        f.attrs["kind"] = KIND
        f["y"] = np.asarray(y, dtype=np.float64)
        for name, values in variables.items():
            f[name] = np.asarray(values)
        for key, value in attrs.items():
            f.attrs[key] = value
    return path
