"""Momentum balances (eqs. 42–49) on a synthetic hydrostatic bed, with and without fluid.

The bed (``bedload.upscaling.synthetic.hydrostatic_bed``): 8 simple-cubic layers of 16 grains
(d = 1, φ = π/6) resting on fixed half-grains, every grain in exact static equilibrium, the
fluid at rest with a hydrostatic pressure. Closed forms used below:

* granulostatics: Σ^p_yy(y) = −(ρ_p − ρ_f) |g| φ (h_s − y) in the bulk, h_s = 8.5 the top of
  the top layer (the apparent weight of the grains above y);
* hydrostatics: Σ^f_yy(y) = −p(y) = −(p_top + ρ_f |g| (L_y − y)).

Tolerances, fixed from the analysis before comparing: (i) in the bulk of the bed, the discrete
layers leave a ripple of relative amplitude 2 exp(−π² h_g²/d²) ≈ 1.0e-4 in the lattice sums,
whose y-derivative on a stress of magnitude S is 2π · 1.0e-4 · S: tolerance 1.5 × that for the
largest S of the balance in closed form (``ripple``); (ii) across the bed surface the centre-
point kernel of eqs. 20–24 differs from the volume fraction at O((d/2)²/(10 σ²)) with σ² =
h_g²/2, i.e. 5 % of the apparent weight (ρ_p − ρ_f) φ |g| (eq. 15's O((d/2h_g)²)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedload.upscaling import upscale
from bedload.upscaling.synthetic import hydrostatic_bed

G = 1.0 / (1.5 * 0.67)
RHO_P, RHO_F = 2.5, 1.0
PHI = math.pi / 6
H_S = 8.5
P_TOP = -RHO_F * G * 10.0  # pressure gauge with zero box mean, as a periodic solver gives


def ripple(stress_max):
    return 1.5 * 2.0 * math.pi * 2.0 * math.exp(-math.pi**2) * stress_max


@pytest.fixture(scope="module")
def wet(tmp_path_factory):
    path = tmp_path_factory.mktemp("bed") / "wet.h5"
    hydrostatic_bed(path, p_top=P_TOP)
    return upscale(path, hg=1.0, window=(0.0, 1.0))


@pytest.fixture(scope="module")
def dry(tmp_path_factory):
    path = tmp_path_factory.mktemp("bed") / "dry.h5"
    hydrostatic_bed(path, fluid=False)
    return upscale(path, hg=1.0, window=(0.0, 1.0))


def bulk(ds):
    y = ds.y.values
    return ~ds.near_wall.values & (y < H_S - 3.0)


def test_granulostatic_stress(wet):
    y = wet.y.values
    b = bulk(wet)
    want = -(RHO_P - RHO_F) * G * PHI * (H_S - y[b])
    np.testing.assert_allclose(wet.Sigma_p_yy.values[b], want, rtol=2e-3)
    np.testing.assert_allclose(wet.P_p.values[b], -want, rtol=2e-3)


def test_hydrostatic_fluid_stress(wet):
    y = wet.y.values
    b = bulk(wet)
    want = -(P_TOP + RHO_F * G * (20.0 - y[b]))
    np.testing.assert_allclose(wet.Sigma_f_yy.values[b], want, atol=2e-3 * np.abs(want).max())


def test_vertical_balances_close(wet):
    b = bulk(wet)
    y = wet.y.values[b]
    grains = (RHO_P - RHO_F) * G * PHI * (H_S - y).max()
    fluid = PHI * np.abs(P_TOP + RHO_F * G * (20.0 - y)).max()
    assert np.max(np.abs(wet.zeta_b_p_y.values[b])) < ripple(grains)
    assert np.max(np.abs(wet.zeta_b_f_y.values[b])) < ripple(fluid)
    inside = ~wet.near_wall.values
    weight = (RHO_P - RHO_F) * PHI * G
    assert np.max(np.abs(wet.zeta_b_p_y.values[inside])) < 0.05 * weight
    # the parts: apparent weight (weight + generalized buoyancy) against ∂Σ^p_yy/∂y
    np.testing.assert_allclose(
        wet.bal_p_y_stress.values[b],
        -(wet.bal_p_y_weight.values[b] + wet.bal_p_y_buoyancy.values[b]), atol=ripple(grains))
    np.testing.assert_allclose(wet.bal_p_y_f1.values[b], 0.0, atol=ripple(fluid))
    # horizontal balances of a bed at rest hold exactly
    for name in ("zeta_b_f_x", "zeta_b_p_x"):
        np.testing.assert_allclose(wet[name].values, 0.0, atol=1e-12)


def test_integral_cumulative_error(wet):
    inside = ~wet.near_wall.values
    weight_above = (RHO_P - RHO_F) * PHI * G * H_S
    assert np.max(np.abs(wet.zeta_ic_p_y.values[inside])) < 0.05 * weight_above


def test_dem_only_bed(dry):
    y = dry.y.values
    b = bulk(dry)
    np.testing.assert_allclose(dry.Sigma_p_yy.values[b], -RHO_P * G * PHI * (H_S - y[b]),
                               rtol=2e-3)
    assert np.max(np.abs(dry.zeta_b_p_y.values[b])) < ripple(RHO_P * G * PHI * (H_S - y[b]).max())
    assert np.isnan(dry.Sigma_f_yy.values).all() and np.isnan(dry.zeta_b_f_y.values).all()
    assert np.isnan(dry.bal_p_y_buoyancy.values).all()
    assert dry.attrs["h_bed_method"] == "phi half-maximum"
    # the half-maximum of φ lies within a grid step of the top of the bed
    assert abs(dry.attrs["h_bed"] - H_S) <= 0.1
    np.testing.assert_array_equal(dry.static.values, y < dry.attrs["h_bed"] - 4.0)


@pytest.mark.parametrize("dynamic", [True, "forces"])
def test_dynamic_pressure_run_gives_the_same_profiles(wet, tmp_path, dynamic):
    # a solver of the dynamic pressure writes planes and/or forces without P_h (flags in
    # /scales); upscaling adds it back
    path = hydrostatic_bed(tmp_path / "dynamic.h5", p_top=P_TOP, dynamic_pressure=dynamic)
    ds = upscale(path, hg=1.0, window=(0.0, 1.0))
    for name in ("Sigma_f_yy", "Sigma_f_yy_pressure", "nfh_y", "nf1_y", "zeta_b_f_y",
                 "zeta_b_p_y", "Sigma_p_yy"):
        np.testing.assert_allclose(ds[name].values, wet[name].values, rtol=1e-12, atol=1e-12)
