"""How far a rung is from the reference run: scalar and profile errors with the reference's band.

Pure functions on arrays (no files), so that the tests can feed them profiles whose errors are
known by hand. The reference is the finest resolved run of a case; its 95 % bands come from the
upscaling (``<name>_lo``/``<name>_hi`` of a profiles file, docs/profiles.md) and from the block
means of its flux series (``bedload.reproduction.pipeline.flux_plateau``).

- ``scalar_error``: a value against the reference value with its 95 % interval;
- ``profile_error``: a profile against the reference's on the reference's heights, over the
  heights ``mask`` keeps: the largest and the root-mean-square difference, and the share of those
  heights where the rung lies inside the reference's band;
- ``flux_barycentre``: the bed height of Fig. 1(d), ∫ y φ u_p dy / ∫ φ u_p dy, the same
  definition for every rung (a kernel-smoothed profile keeps the first moment of the flux
  density, so smoothed and unsmoothed profiles compare);
- ``surface_height``: where φ falls, coming down from the clear fluid, to half its largest value:
  the bed surface, the same definition for every rung (a symmetric kernel keeps a step's
  half-height where it is);
- ``block_interval``: mean and 95 % interval of a ratio of sums over snapshots by block means
  (Student's t), the form ``flux_plateau`` uses for q.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from bedload.errors import BedloadError

DENSE_PHI = 0.025
"""⟨u_p⟩^p is compared where the reference's φ is at least this: Fig. 1(d) of the paper dashes
the granular velocity below it (too few grains for a mean)."""

MAX_BLOCKS = 30
"""At most this many blocks for a block-means interval (``flux_plateau``'s number)."""


def on_heights(y_target: ArrayLike, y: ArrayLike, values: ArrayLike) -> np.ndarray:
    """``values`` given on the increasing heights ``y``, linearly interpolated onto ``y_target``;
    NaN outside [y₀, y_end] and wherever a bracketing value is NaN."""
    y_target = np.asarray(y_target, dtype=float)
    y, values = np.asarray(y, dtype=float), np.asarray(values, dtype=float)
    if y.shape != values.shape or y.ndim != 1:
        raise BedloadError(f"heights and values differ in shape: {y.shape} against {values.shape}")
    if y.size < 2 or np.any(np.diff(y) <= 0):
        raise BedloadError("heights must be at least two and strictly increasing")
    out = np.interp(y_target, y, np.nan_to_num(values))
    bad = np.interp(y_target, y, (~np.isfinite(values)).astype(float)) > 0.0
    out[bad | (y_target < y[0]) | (y_target > y[-1])] = np.nan
    return out


def scalar_error(value: float, reference: float, band: Sequence[float] | None = None) -> dict[str, Any]:
    """``value`` against ``reference``: the difference, the relative error |Δ|/|reference| and,
    with the reference's 95 % interval ``band`` = (low, high), whether ``value`` lies inside it
    and the interval's half width relative to the reference."""
    if not (math.isfinite(value) and math.isfinite(reference)):
        return {"difference": math.nan, "rel_error": math.nan, "inside_band": None,
                "band": list(band) if band is not None else None, "band_rel_half_width": None}
    if reference == 0.0:
        raise BedloadError("a relative error needs a non-zero reference value")
    out: dict[str, Any] = {"difference": value - reference,
                           "rel_error": abs(value - reference) / abs(reference),
                           "band": None, "inside_band": None, "band_rel_half_width": None}
    if band is not None:
        low, high = float(band[0]), float(band[1])
        if not low <= high:
            raise BedloadError(f"a band needs low <= high, got [{low:g}, {high:g}]")
        out.update(band=[low, high], inside_band=bool(low <= value <= high),
                   band_rel_half_width=0.5 * (high - low) / abs(reference))
    return out


def profile_error(reference: ArrayLike, values: ArrayLike, mask: ArrayLike,
                  low: ArrayLike | None = None, high: ArrayLike | None = None) -> dict[str, Any]:
    """A profile (``values``) against the reference's on the same heights, over the heights
    where ``mask`` is true and both are finite: ``max_abs`` and ``rms`` of the difference,
    ``compared`` (the share of the masked heights where both are finite: a rung without grains
    somewhere the reference has some is not compared there, and says so), and, with the
    reference's band (``low``, ``high``), ``inside_band`` (the share of compared heights where
    the rung is inside it) and ``band_half_width`` (the band's median half width there)."""
    ref = np.asarray(reference, dtype=float)
    val = np.asarray(values, dtype=float)
    keep = np.asarray(mask, dtype=bool)
    if not ref.shape == val.shape == keep.shape:
        raise BedloadError(f"profiles differ in shape: reference {ref.shape}, rung {val.shape}, "
                           f"mask {keep.shape}")
    both = keep & np.isfinite(ref) & np.isfinite(val)
    masked = int(keep.sum())
    out: dict[str, Any] = {"heights": int(both.sum()),
                           "compared": float(both.sum() / masked) if masked else 0.0,
                           "max_abs": math.nan, "rms": math.nan, "inside_band": None,
                           "band_half_width": None}
    if not both.any():
        return out
    diff = val[both] - ref[both]
    out["max_abs"] = float(np.max(np.abs(diff)))
    out["rms"] = float(np.sqrt(np.mean(diff**2)))
    if low is not None and high is not None:
        lo = np.asarray(low, dtype=float)[both]
        hi = np.asarray(high, dtype=float)[both]
        finite = np.isfinite(lo) & np.isfinite(hi)
        if finite.any():
            v = val[both][finite]
            out["inside_band"] = float(np.mean((v >= lo[finite]) & (v <= hi[finite])))
            out["band_half_width"] = float(np.median(0.5 * (hi[finite] - lo[finite])))
    return out


def flux_barycentre(y: ArrayLike, phi: ArrayLike, u_p: ArrayLike) -> float:
    """The bed height of Fig. 1(d), ∫ y φ u_p dy / ∫ φ u_p dy (trapezoids; heights where φ u_p
    is not finite count as no flux); NaN when nothing moves."""
    y = np.asarray(y, dtype=float)
    flux = np.nan_to_num(np.asarray(phi, dtype=float) * np.asarray(u_p, dtype=float))
    total = float(np.trapezoid(flux, y))
    return float(np.trapezoid(y * flux, y)) / total if total > 0.0 else math.nan


def surface_height(y: ArrayLike, phi: ArrayLike, keep: ArrayLike | None = None) -> float:
    """The highest height where φ equals half its largest value over ``keep`` (default: all
    heights), linearly interpolated between the two heights that bracket it; NaN without
    grains."""
    y, phi = np.asarray(y, dtype=float), np.nan_to_num(np.asarray(phi, dtype=float))
    keep = np.ones_like(y, dtype=bool) if keep is None else np.asarray(keep, dtype=bool)
    if y.shape != phi.shape or keep.shape != y.shape:
        raise BedloadError(f"heights, φ and mask differ in shape: {y.shape}, {phi.shape}, {keep.shape}")
    if not keep.any() or phi[keep].max() <= 0.0:
        return math.nan
    half = 0.5 * float(phi[keep].max())
    above = np.nonzero(phi >= half)[0]
    top = int(above.max())
    if top == y.size - 1:
        return float(y[-1])
    lo, hi = phi[top], phi[top + 1]
    return float(y[top] + (lo - half) / (lo - hi) * (y[top + 1] - y[top]))


def block_interval(numerators: ArrayLike, denominators: ArrayLike) -> dict[str, float]:
    """Σ numerators / Σ denominators over a series of snapshots, and its 95 % interval: the
    series cut into at most ``MAX_BLOCKS`` blocks (taken as longer than its correlation time),
    the block ratios' Student-t interval, centred on the whole series' ratio."""
    from scipy import stats

    num = np.asarray(numerators, dtype=float)
    den = np.asarray(denominators, dtype=float)
    if num.shape != den.shape or num.ndim != 1:
        raise BedloadError(f"numerators and denominators differ in shape: {num.shape}, {den.shape}")
    if num.size < 4:
        raise BedloadError(f"a block interval needs at least 4 snapshots, got {num.size}")
    blocks = min(MAX_BLOCKS, num.size // 2)
    ratios = np.array([n.sum() / d.sum() for n, d in
                       zip(np.array_split(num, blocks), np.array_split(den, blocks), strict=True)])
    value = float(num.sum() / den.sum())
    half = float(stats.t.ppf(0.975, blocks - 1) * ratios.std(ddof=1) / math.sqrt(blocks))
    return {"value": value, "low": value - half, "high": value + half, "blocks": float(blocks)}


