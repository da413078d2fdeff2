"""Upscaling: Jackson's Gaussian averaging of a run file into mesoscale profiles.

Sec. III and IV A of Fry et al. (2024), Appendices B and C. ``upscale(path, hg=1.0, window=None,
samples=None, output=None)`` returns an ``xarray.Dataset`` of profiles over y (volume fractions,
phase velocities, stresses and their parts, fluid–particle forces, every term of the momentum
balances eqs. 42–49 with their errors, rheology inputs, 95 % bands) and optionally writes the
profiles file; ``open_profiles(path)`` reads one back. Names and units: docs/profiles.md.

The API function ``bedload.upscale`` calls ``upscale``; the package has another
name so that importing it never rebinds that function.
"""

from bedload.upscaling.pipeline import upscale
from bedload.upscaling.profiles_file import open_profiles, write_profiles

__all__ = ["open_profiles", "upscale", "write_profiles"]
