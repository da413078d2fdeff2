"""Time statistics: sampling the averaging window, f_conv of eq. (8), confidence bands.

The paper averages over [550, t_max]/Γ̇ with 150 samples 5/Γ̇ apart, taken as uncorrelated, and
draws 95 % confidence intervals "using the geometric standard deviation ... for each
uncorrelated time sample" (Figs. 7, 10, 12). Here, at each height, with x_s the per-sample
values of a quantity, N the number of finite samples and t the two-sided 95 % Student quantile
for N − 1 degrees of freedom:

* if every x_s has the sign of the central value c (c ≠ 0): the geometric standard deviation
  GSD = exp(std(ln|x_s|)) gives the band [c / GSD^(t/√N), c · GSD^(t/√N)] (ordered);
* otherwise (sign changes, as in the static bed): the arithmetic band c ± t std(x_s)/√N.

The central value c is the quantity built from the time-averaged sums (a ratio of means), so
the band is centred on what is plotted. ``lag_autocorrelation`` tells whether the samples of a
series are in fact uncorrelated at the sampling interval.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import stats

from bedload.errors import BedloadError

PAPER_T0 = 550.0
PAPER_SAMPLES = 150


def select_samples(times: np.ndarray, t0: float, t1: float, samples: int | None) -> np.ndarray:
    """Indices of the snapshots used: ``samples`` of them, as evenly spread over [t0, t1] as
    the stored snapshots allow (all snapshots in the window when ``samples`` is None); t0 = t1
    picks the one snapshot at that time (a single-snapshot look, without a confidence band)."""
    if t1 < t0:
        raise BedloadError(f"empty averaging window [{t0:g}, {t1:g}] (T0 after T1)")
    slack = 1e-9 * max(1.0, abs(t1))
    inside = np.nonzero((times >= t0 - slack) & (times <= t1 + slack))[0]
    if len(inside) == 0:
        raise BedloadError(
            f"no snapshot in the window [{t0:g}, {t1:g}] (snapshots span "
            f"[{times.min():g}, {times.max():g}]); choose another with --window T0 T1"
        )
    if samples is None or samples >= len(inside):
        if samples is not None and samples > len(inside):
            raise BedloadError(
                f"--samples {samples} asked, but the window [{t0:g}, {t1:g}] holds only "
                f"{len(inside)} snapshots"
            )
        return inside
    if samples < 1:
        raise BedloadError("--samples must be at least 1")
    targets = np.linspace(times[inside[0]], times[inside[-1]], samples)
    picked = inside[np.abs(times[inside][None, :] - targets[:, None]).argmin(axis=1)]
    return np.unique(picked)


def f_conv(t: np.ndarray, f: np.ndarray) -> np.ndarray:
    """f_conv(t) = 1/(t_max − t) ∫_t^{t_max} f dτ (eq. 8), trapezoidal; NaN at t = t_max."""
    dt = np.diff(t)
    pieces = 0.5 * dt * (f[1:] + f[:-1])
    tail = np.concatenate([np.cumsum(pieces[::-1])[::-1], [0.0]])
    with np.errstate(invalid="ignore", divide="ignore"):
        out = tail / (t[-1] - t)
    out[-1] = np.nan
    return out


def lag_autocorrelation(x: np.ndarray, lag: int = 1) -> float:
    """Sample autocorrelation of x at ``lag`` samples (≈ 0 for uncorrelated samples)."""
    x = np.asarray(x, dtype=np.float64)
    x = x - x.mean()
    den = float(x @ x)
    if len(x) <= lag or den == 0.0:
        return float("nan")
    return float(x[lag:] @ x[:-lag]) / den


def confidence_band(
    per_sample: np.ndarray, central: np.ndarray, level: float = 0.95
) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) 95 % band of ``central`` from per-sample values (samples along axis 0)."""
    x = np.asarray(per_sample, dtype=np.float64)
    finite = np.isfinite(x)
    count = finite.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN heights: band is NaN
        tq = stats.t.ppf(0.5 + 0.5 * level, np.maximum(count - 1, 1))
        root = np.sqrt(np.maximum(count, 1))
        sign = np.sign(central)
        same_sign = np.all(np.where(finite, x * sign > 0, True), axis=0) & (sign != 0)
        logs = np.where(finite & (x * sign > 0), np.log(np.abs(np.where(finite, x, 1.0))), np.nan)
        factor = np.exp(tq * np.nanstd(logs, axis=0, ddof=1) / root)
        half = tq * np.nanstd(np.where(finite, x, np.nan), axis=0, ddof=1) / root
        a = np.where(same_sign, central / factor, central - half)
        b = np.where(same_sign, central * factor, central + half)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    bad = (count < 2) | ~np.isfinite(central)
    return np.where(bad, np.nan, lo), np.where(bad, np.nan, hi)
