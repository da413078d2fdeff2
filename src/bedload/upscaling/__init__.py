"""Upscaling: Jackson's Gaussian averaging of a run file into mesoscale profiles.

Sec. III and IV A of Fry et al. (2024), Appendices B and C. ``upscale(path, hg=1.0, window=None,
samples=None, output=None)`` returns an ``xarray.Dataset`` of profiles over y (volume fractions,
phase velocities, stresses and their parts, fluid–particle forces, every term of the momentum
balances eqs. 42–49 with their errors, rheology inputs, 95 % bands) and optionally writes the
profiles file; ``open_profiles(path)`` reads one back. Names and units: docs/profiles.md.

The API function ``bedload.upscale`` calls ``upscale``; the package has another
name so that importing it never rebinds that function.

These three names are imported on first use (``__getattr__``): every import of a submodule (the
weight kernels that the unresolved rung reuses, the profiles file that rung 0 writes) runs this
file, and the pipeline behind ``upscale`` imports xarray and scipy.stats.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from bedload.upscaling.pipeline import upscale
    from bedload.upscaling.profiles_file import open_profiles, write_profiles

__all__ = ["open_profiles", "upscale", "write_profiles"]


def __getattr__(name: str) -> Any:
    if name == "upscale":
        from bedload.upscaling.pipeline import upscale as found
    elif name == "open_profiles":
        from bedload.upscaling.profiles_file import open_profiles as found
    elif name == "write_profiles":
        from bedload.upscaling.profiles_file import write_profiles as found
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = found
    return found
