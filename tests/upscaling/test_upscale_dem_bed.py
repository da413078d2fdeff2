"""The vertical granular balance of real DEM-only beds (eq. 46 without fluid).

tests/data/dem_bed_run_<seed>.h5 are run files written by ``bedload run configs/dem_bed.toml``
(docs/dem.md: 170 polydisperse grains settled on the rough wall, t_col = 1e-3; see
tests/data/README.md); their last snapshot is the bed at rest by the DEM's kinetic-energy and
static-equilibrium criteria: net forces F_p = Σ_q f^{pq} + m_p g below 1e-3 of the weights
(max 8.5e-4 and 1.9e-4). The first data, settled by the energy criterion alone, still rang on
their stiff contacts (median F_p 5 % and 23 % of the weights, up to 5.6 m g). A snapshot's
balance has the inertial density Σ_p G(y, y_p) F_p, which eq. (46) (steady flow) has not;
it is now below 3e-4 of the largest weight.

Checks (h_g = d, outside the near-wall region):

1. exact identity: with the contact stress spread along the branches and the mass at the
   centres, ∂Σ^p_line,yy/∂y + ρ_p n⟨V_p⟩ g_y = Σ_p G(y, y_p) F_p,y (Goldhirsch), with the
   kernel of eq. (11) and F_p computed here from the run's contact list: to 2e-3 of the
   largest weight ρ_p φ |g| (the per-height normalisation is uniform to 1e-4 off the walls,
   plus the finite-difference derivative);
2. the paper's form (eq. 24, weight ρ_p φ g), its error ζ_b^{p,y} less Σ_p G F_p,y: the bulk
   mean over [wall + 3 h_g, h_bed − 1] within 3 % of the mean weight, and locally within 25 %
   of ρ_p φ |g| below h_bed + 1 — tolerances fixed on a first bed (seed 12345, t_col = 1e-2)
   for the raw ζ_b^{p,y}; applied to the raw error they failed on the ringing bed 2024 (4.0 %
   and 39 %) and pass on the static one (−0.22 %, 11 %; 12345: −1.3 %, 14 %);
3. integral form |ζ_ic^{p,y}| <= 3 % of the weight above (raw): fails near the bed surface,
   where the weight above vanishes (strict xfail), static beds included.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import ROOT
from scipy.integrate import cumulative_trapezoid
from scipy.special import erf

from bedload.io.runfile import open_run
from bedload.upscaling import upscale

DATA = ROOT / "tests" / "data"
SEEDS = (12345, 2024)
RHO_P, G = 2.5, 1.0


def load(seed):
    path = DATA / f"dem_bed_run_{seed}.h5"
    with open_run(path) as run:
        t_rest = float(run.snapshot_times[-1])
        snap, static, box = run.snapshot(-1), run.static, run.geometry["box"]
    ds = upscale(path, hg=1.0, window=(t_rest - 0.5, t_rest))
    # net force on every grain from the contact list (force on i, −force on j) and the weight
    pairs = snap["contacts/pairs"].astype(int)
    diameter = static["particles/diameter"]
    net = np.zeros((len(diameter), 3))
    for (i, j), force in zip(pairs, snap["contacts/force"], strict=False):
        net[i] += force
        if j >= 0:
            net[j] -= force
    net[:, 1] -= RHO_P * math.pi * diameter**3 / 6.0 * G
    mobile = static["particles/mobile"].astype(bool)
    y, ly, hg = ds.y.values, float(box[1]), 1.0
    norm = 0.5 * hg * math.sqrt(math.pi) * (erf(y / hg) + erf((ly - y) / hg))
    kernel = np.exp(-(((y[:, None] - snap["particles/position"][mobile, 1][None, :]) / hg) ** 2))
    kernel /= (float(box[0]) * float(box[2]) * norm)[:, None]
    return ds, kernel @ net[mobile, 1]


@pytest.fixture(scope="module", params=SEEDS)
def bed(request):
    return load(request.param)


def region(ds):
    return ~ds.near_wall.values & (ds.y.values <= ds.attrs["h_bed"] + 1.0)


def test_dem_bed_is_dem_only(bed):
    ds, _ = bed
    assert ds.attrs["has_fluid"] == 0 and np.isnan(ds.Sigma_f_yy.values).all()
    assert ds.attrs["samples"] == 1 and np.isnan(ds.attrs["eta_f"])  # dry: no viscosity
    assert ds.attrs["h_bed_method"] == "phi half-maximum"  # creeping, not transporting
    bulk = ~ds.near_wall.values & (ds.y.values < ds.attrs["h_bed"] - 1.0)
    assert 0.57 <= ds.phi.values[bulk].mean() <= 0.64  # random loose to close packing
    assert (ds.P_p.values[bulk] > 0).all()


def test_exact_identity_with_the_branch_contact_stress(bed):
    ds, inertia = bed
    inside = ~ds.near_wall.values
    scale = RHO_P * G * ds.phi.values.max()
    residual = ds.zeta_b_p_y_line.values - inertia
    assert np.max(np.abs(residual[inside])) <= 2e-3 * scale


def paper_form_criteria(ds, error):
    y = ds.y.values
    weight = RHO_P * G * ds.phi.values
    r = region(ds)
    bulk = r & (y <= ds.attrs["h_bed"] - 1.0)
    assert abs(error[bulk].mean()) <= 0.03 * weight[bulk].mean()
    assert np.max(np.abs(error[r]) / weight[r]) <= 0.25


def test_paper_form_balance_less_the_inertia(bed):
    ds, inertia = bed
    paper_form_criteria(ds, ds.zeta_b_p_y.values - inertia)
    # the apparent weight is the term that balances the stress divergence
    bulk = region(ds) & (ds.y.values <= ds.attrs["h_bed"] - 1.0)
    np.testing.assert_allclose(ds.bal_p_y_stress.values[bulk].mean(),
                               -ds.bal_p_y_weight.values[bulk].mean(), rtol=0.05)


@pytest.mark.parametrize("seed", SEEDS)
def test_paper_form_balance_raw(seed):
    ds, _ = load(seed)
    paper_form_criteria(ds, ds.zeta_b_p_y.values)


@pytest.mark.xfail(strict=True, reason=(
    "criterion mis-posed, kept as fixed: relative to the weight above, which vanishes at the "
    "bed surface, ζ_ic reaches 13 % (12345) and 8.6 % (2024) at h_bed + 1 on the static beds "
    "(6.6 %, 4.3 % below h_bed): the centre-point error of eq. (24) integrated, not vibration"))
def test_integral_balance(bed):
    ds, _ = bed
    y, phi = ds.y.values, ds.phi.values
    above = RHO_P * G * (np.trapezoid(phi, y) - cumulative_trapezoid(phi, y, initial=0.0))
    r = region(ds)
    assert np.max(np.abs(ds.zeta_ic_p_y.values[r]) / above[r]) <= 0.03
