"""Time statistics: window sampling, f_conv of eq. (8), 95 % bands."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from bedload.errors import BedloadError
from bedload.upscaling.timestats import confidence_band, f_conv, lag_autocorrelation, select_samples


def test_f_conv_of_a_linear_series_is_its_tail_mean():
    t = np.linspace(0.0, 1300.0, 261)
    f = 2.0 + 0.01 * t
    got = f_conv(t, f)
    # (1/(T − t)) ∫_t^T (2 + 0.01 τ) dτ = 2 + 0.005 (T + t), exact for the trapezoid rule
    np.testing.assert_allclose(got[:-1], 2.0 + 0.005 * (1300.0 + t[:-1]), rtol=1e-13)
    assert np.isnan(got[-1])


def test_select_samples_spreads_over_the_window():
    times = np.arange(0.0, 1301.0, 1.0)
    idx = select_samples(times, 550.0, 1300.0, 150)
    assert len(idx) == 150 and times[idx[0]] == 550.0 and times[idx[-1]] == 1300.0
    assert np.all(np.abs(np.diff(times[idx]) - 750.0 / 149) <= 1.0)
    np.testing.assert_array_equal(select_samples(times, 10.0, 12.0, None), [10, 11, 12])
    with pytest.raises(BedloadError, match="holds only 3"):
        select_samples(times, 10.0, 12.0, 5)
    with pytest.raises(BedloadError, match="--window"):
        select_samples(times, 2000.0, 2100.0, None)
    np.testing.assert_array_equal(select_samples(times, 600.0, 600.0, None), [600])
    with pytest.raises(BedloadError, match="T0 after T1"):
        select_samples(times, 601.0, 600.0, None)


def test_geometric_band_of_lognormal_samples():
    rng = np.random.default_rng(1)
    n, sigma = 150, 0.3
    x = np.exp(rng.normal(0.0, sigma, size=(n, 4))) * np.array([1.0, 2.0, 3.0, 4.0])
    central = np.exp(np.log(x).mean(axis=0))
    lo, hi = confidence_band(x, central)
    s = np.log(x).std(axis=0, ddof=1)
    factor = np.exp(stats.t.ppf(0.975, n - 1) * s / np.sqrt(n))
    np.testing.assert_allclose(lo, central / factor, rtol=1e-12)
    np.testing.assert_allclose(hi, central * factor, rtol=1e-12)


def test_band_of_signed_samples_is_arithmetic_and_negative_ones_geometric():
    x = np.array([[-1.0, -2.0], [1.0, -3.0], [2.0, -2.5], [0.5, -2.2]])
    central = x.mean(axis=0)
    lo, hi = confidence_band(x, central)
    half = stats.t.ppf(0.975, 3) * x[:, 0].std(ddof=1) / 2.0
    assert lo[0] == pytest.approx(central[0] - half) and hi[0] == pytest.approx(central[0] + half)
    factor = np.exp(stats.t.ppf(0.975, 3) * np.log(-x[:, 1]).std(ddof=1) / 2.0)
    assert lo[1] == pytest.approx(central[1] * factor)
    assert hi[1] == pytest.approx(central[1] / factor)
    lo, hi = confidence_band(x[:1], central)
    assert np.isnan(lo).all() and np.isnan(hi).all()


def test_lag_autocorrelation():
    rng = np.random.default_rng(2)
    assert abs(lag_autocorrelation(rng.normal(size=4000))) < 0.05
    assert lag_autocorrelation(np.cumsum(rng.normal(size=4000))) > 0.9
