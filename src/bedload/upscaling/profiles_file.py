"""The profiles file: HDF5 written with h5py in the netCDF-4 layout (docs/profiles.md).

Each coordinate (``y``, ``t_sample``, ``t_series``) is an HDF5 dimension scale and every
variable is attached to its dimension, so ``xarray.open_dataset(path, engine="h5netcdf")`` reads
the file where h5netcdf is installed; ``open_profiles`` reads it with h5py alone. Booleans are
stored as int8 with the attribute ``dtype = "bool"`` (xarray's own convention) and come back as
booleans. Dataset attributes are root attributes.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import h5py
import numpy as np

from bedload.errors import RunFileError

if TYPE_CHECKING:
    import xarray as xr

KIND = "bedload-profiles"
VERSION = 1


def write_profiles(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` (as returned by ``upscale``) atomically to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with h5py.File(tmp, "w") as h5:
        h5.attrs["kind"] = KIND
        h5.attrs["profiles_version"] = VERSION
        for key, value in ds.attrs.items():
            h5.attrs[key] = value
        for name in ds.coords:
            var = ds.coords[name]
            dset = h5.create_dataset(name, data=np.asarray(var.values, dtype=np.float64))
            dset.make_scale(name)
            dset.attrs.update(var.attrs)
        for name, var in ds.data_vars.items():
            values = np.asarray(var.values)
            attrs = dict(var.attrs)
            if values.dtype == bool:
                values, attrs["dtype"] = values.astype(np.int8), "bool"
            dset = h5.create_dataset(name, data=values)
            for axis, dim in enumerate(var.dims):
                dset.dims[axis].attach_scale(h5[dim])
            dset.attrs.update(attrs)
    tmp.replace(path)
    return path


def open_profiles(path: str | Path) -> xr.Dataset:
    """Read a profiles file written by ``write_profiles`` into an ``xarray.Dataset``."""
    # xarray (about 0.8 s of start-up) only here: every config load imports the rung-0 scene
    # kind, which writes profiles files through this module
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise RunFileError(f"{path}: no such file")
    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise RunFileError(f"{path}: not a readable HDF5 file ({exc})") from None
    with h5:
        if h5.attrs.get("kind") != KIND:
            raise RunFileError(f"{path}: not a bedload profiles file")
        coords, data = {}, {}
        for name, dset in h5.items():
            attrs = {k: v for k, v in dset.attrs.items()
                     if k not in ("CLASS", "NAME", "REFERENCE_LIST", "DIMENSION_LIST")}
            values = dset[...]
            if dset.is_scale:
                coords[name] = (name, values, attrs)
                continue
            dims = tuple(h5[d[0].name].name.lstrip("/") for d in dset.dims)
            if attrs.pop("dtype", None) == "bool":
                values = values.astype(bool)
            data[name] = (dims, values, attrs)
        attrs = {k: v for k, v in h5.attrs.items() if k not in ("kind", "profiles_version")}
    return xr.Dataset(data, coords=coords, attrs=attrs)
