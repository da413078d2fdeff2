"""Fits of bedload.rheology.fits: recovery, coverage, exclusions and clear errors."""

import dataclasses

import numpy as np
import pytest
from scipy import stats

from bedload.errors import BedloadError, RunFileError
from bedload.rheology import fits, laws
from bedload.rheology.profiles import from_dataset, make_profiles, read_profiles, write_profiles
from bedload.rheology.synthetic import SyntheticSetup, SyntheticTruth, synthetic_profiles

TRUTH = SyntheticTruth()
TRUE = {"beta": TRUTH.beta_value, "phi_m": TRUTH.phi_m, "phi_c": TRUTH.phi_c, "b": TRUTH.b,
        "mu1": TRUTH.mu1, "mu2": TRUTH.mu2, "sqrt_k0": TRUTH.sqrt_k0}
CASE_FITS = (fits.fit_beta, fits.fit_phi_m, fits.fit_phi_k, fits.fit_mu_k)
DRAWS = 200
# Fixed before looking at any result: the central 99.9 % of Binomial(200, 0.95), i.e. [179, 198].
COVERAGE_RANGE = (int(stats.binom.ppf(0.0005, DRAWS, 0.95)),
                  int(stats.binom.isf(0.0005, DRAWS, 0.95)))


def _replace(p, **variables):
    return make_profiles(p.source, p.y, {**p.variables, **variables}, p.attrs)


def test_single_draw_recovers_the_truth_inside_the_intervals():
    p = synthetic_profiles(seed=11)
    for fit in CASE_FITS:
        result = fit(p)
        for name, par in result.parameters.items():
            assert par.ci_low < TRUE[name] < par.ci_high, (name, par)
            assert par.ci_low < par.value < par.ci_high
        assert result.n_points == result.residuals.size > 0
        assert result.residual_rms == pytest.approx(np.sqrt(np.mean(result.residuals**2)))


def test_coverage_over_repeated_draws():
    assert COVERAGE_RANGE == (179, 198)
    rng = np.random.default_rng(2024)
    hits = dict.fromkeys(TRUE, 0)
    for _ in range(DRAWS):
        p = synthetic_profiles(seed=rng)
        for fit in CASE_FITS:
            for name, par in fit(p).parameters.items():
                hits[name] += par.ci_low <= TRUE[name] <= par.ci_high
    for name, count in hits.items():
        assert COVERAGE_RANGE[0] <= count <= COVERAGE_RANGE[1], (name, count)


def test_treating_correlated_points_as_independent_undercovers():
    # Why the correlation matters: with correlation_length=0 the intervals are far too narrow.
    rng = np.random.default_rng(99)
    hits = 0
    for _ in range(100):
        par = fits.fit_beta(synthetic_profiles(seed=rng), correlation_length=0.0)["beta"]
        hits += par.ci_low <= TRUE["beta"] <= par.ci_high
    assert hits < 80


def test_beta_scaling_coverage_across_cases():
    cases = [(0.1, 0.22), (0.1, 0.67), (1.0, 0.33), (1.0, 0.67), (10.0, 0.4), (10.0, 0.67)]
    rng = np.random.default_rng(7)
    hits = {"beta0": 0, "a": 0}
    for _ in range(DRAWS):
        betas = []
        for re_p, theta in cases:
            p = synthetic_profiles(SyntheticTruth(re_p=re_p, theta=theta), seed=rng)
            betas.append(fits.CaseBeta(re_p, theta, 2.5, fits.fit_beta(p)["beta"]))
        result = fits.fit_beta_scaling(betas)
        hits["beta0"] += result["beta0"].ci_low <= 0.565 <= result["beta0"].ci_high
        hits["a"] += result["a"].ci_low <= 0.85 <= result["a"].ci_high
    for name, count in hits.items():
        assert COVERAGE_RANGE[0] <= count <= COVERAGE_RANGE[1], (name, count)


def test_beta_fit_with_independent_noise_is_textbook_least_squares():
    rng = np.random.default_rng(5)
    p = synthetic_profiles(setup=SyntheticSetup(hg=0.0), seed=rng)
    result = fits.fit_beta(p, correlation_length=0.0)
    mask = (~p.get("static") & ~p.get("near_wall") & (p.get("phi") >= 0.01)
            & (p.get("phi") <= 0.5))
    x = -np.log1p(-p.get("phi")[mask])
    y = np.log(p.get("eta_eq_f")[mask])
    beta = np.sum(x * y) / np.sum(x * x)
    n = x.size
    se = np.sqrt(np.sum((y - beta * x) ** 2) / (n - 1) / np.sum(x * x))
    half = stats.t.ppf(0.975, n - 1) * se
    par = result["beta"]
    assert par.value == pytest.approx(beta, rel=1e-9)
    assert par.ci_high - par.value == pytest.approx(half, rel=1e-6)
    assert result.dof == pytest.approx(n - 1)


def test_static_zone_and_walls_are_excluded():
    p = synthetic_profiles(seed=3)
    reference = [fit(p) for fit in CASE_FITS]
    hidden = p.get("static") | p.get("near_wall")
    garbage = {name: np.where(hidden, np.nan, p.get(name))
               for name in ("phi", "eta_eq_f", "eta_eq_m", "K", "mu_eq_p")}
    spoiled = _replace(p, **garbage)
    for fit, ref in zip(CASE_FITS, reference, strict=False):
        result = fit(spoiled)
        for name in ref.parameters:
            assert result[name].value == ref[name].value
        assert result.excluded["static"] == int(np.count_nonzero(p.get("static")))


def test_nan_inside_the_window_is_an_error():
    p = synthetic_profiles(seed=4)
    eta = p.get("eta_eq_f").copy()
    phi = p.get("phi")
    inside = np.flatnonzero(~p.get("static") & (phi > 0.2) & (phi < 0.4))[0]
    eta[inside] = np.nan
    with pytest.raises(BedloadError, match="non-finite value.*eta_eq_f"):
        fits.fit_beta(_replace(p, eta_eq_f=eta))
    k = p.get("K").copy()
    k[inside] = np.nan
    with pytest.raises(BedloadError, match="non-finite value.*K"):
        fits.fit_phi_k(_replace(p, K=k))


def test_empty_and_too_small_windows_are_errors():
    p = synthetic_profiles(seed=5)
    with pytest.raises(BedloadError, match="empty phi range"):
        fits.fit_beta(p, phi_range=(0.5, 0.1))
    with pytest.raises(BedloadError, match=r"no point in the beta fit window .*static"):
        fits.fit_beta(p, phi_range=(0.95, 0.99))
    with pytest.raises(BedloadError, match="too few"):
        fits.fit_mu_k(p, k_range=(1.0, 1.5))
    with pytest.raises(BedloadError, match="empty K range"):
        fits.fit_phi_k(p, k_range=(2.0, 1.0))


def test_non_positive_viscosity_is_an_error():
    p = synthetic_profiles(seed=6)
    eta = p.get("eta_eq_m").copy()
    phi = p.get("phi")
    eta[np.flatnonzero(~p.get("static") & (phi > 0.3) & (phi < 0.5))[0]] = -1
    with pytest.raises(BedloadError, match="non-positive"):
        fits.fit_phi_m(_replace(p, eta_eq_m=eta))


def test_missing_variables_and_attributes():
    p = synthetic_profiles(seed=7)
    variables = {k: v for k, v in p.variables.items() if k != "static"}
    with pytest.raises(RunFileError, match="no variable 'static'"):
        fits.fit_beta(make_profiles("x.h5", p.y, variables, p.attrs))
    with pytest.raises(RunFileError, match="lacks attribute"):
        make_profiles("x.h5", p.y, p.variables, {"Re_p": 1.0})
    attrs = {k: v for k, v in p.attrs.items() if k != "hg"}
    with pytest.raises(BedloadError, match="no 'hg' attribute"):
        fits.fit_beta(make_profiles("x.h5", p.y, p.variables, attrs))
    assert fits.fit_beta(make_profiles("x.h5", p.y, p.variables, attrs),
                         correlation_length=0.5)["beta"].value > 0


def test_beta_scaling_needs_enough_distinct_cases():
    par = fits.Parameter("beta", 1.0, 0.1, 0.8, 1.2)
    with pytest.raises(BedloadError, match="at least 4 cases"):
        fits.fit_beta_scaling([fits.CaseBeta(1.0, 0.67, 2.5, par)] * 3)
    with pytest.raises(BedloadError, match="not identifiable"):
        fits.fit_beta_scaling([fits.CaseBeta(1.0, 0.67, 2.5, par)] * 5)


def test_joint_granular_fit_over_cases_narrows_the_interval():
    cases = [synthetic_profiles(SyntheticTruth(re_p=re_p), seed=s)
             for s, re_p in enumerate((0.1, 1.0, 10.0))]
    single = fits.fit_phi_k(cases[0])
    joint = fits.fit_phi_k(cases)
    assert joint.n_points == sum(fits.fit_phi_k(c).n_points for c in cases)
    width = lambda r: r["b"].ci_high - r["b"].ci_low  # noqa: E731
    assert width(joint) < width(single)
    assert joint["b"].ci_low < TRUTH.b < joint["b"].ci_high


def test_file_and_dataset_readers_agree(tmp_path):
    xarray = pytest.importorskip("xarray")
    p = synthetic_profiles(seed=8)
    path = write_profiles(tmp_path / "p.h5", p.y, p.variables, p.attrs)
    from_file = read_profiles(path)
    ds = xarray.Dataset({k: ("y", v) for k, v in p.variables.items()}, coords={"y": p.y},
                        attrs=p.attrs)
    from_ds = from_dataset(ds)
    for fit in CASE_FITS:
        assert fit(from_file)[next(iter(fit(p).parameters))].value == pytest.approx(
            fit(from_ds)[next(iter(fit(p).parameters))].value, rel=1e-12)
    assert from_file.get("static").dtype == bool


def test_foreign_kind_is_refused():
    p = synthetic_profiles(seed=10)
    with pytest.raises(RunFileError, match="not a profiles file"):
        make_profiles("x.h5", p.y, p.variables, {**p.attrs, "kind": "bedload-run"})


def test_bad_files(tmp_path):
    with pytest.raises(RunFileError, match="no such file"):
        read_profiles(tmp_path / "missing.h5")
    junk = tmp_path / "junk.h5"
    junk.write_text("not hdf5")
    with pytest.raises(RunFileError, match="not an HDF5 file, so not a bedload profiles file"):
        read_profiles(junk)


def test_fit_result_json_layout():
    result = fits.fit_phi_k(synthetic_profiles(seed=9))
    data = result.to_json()
    assert set(data) >= {"law", "parameters", "n_points", "residual_rms", "range", "dof"}
    assert set(data["parameters"]["phi_c"]) == {"value", "stderr", "ci_low", "ci_high"}
    assert data["range"] == {"phi": list(fits.GRANULAR_PHI), "K": list(fits.GRANULAR_K)}
    assert len(data["residuals"]) == data["n_points"]


def test_truth_of_synthetic_beta_is_eq51():
    truth = dataclasses.replace(TRUTH, re_p=10.0)
    assert truth.beta_value == pytest.approx(float(laws.beta_from_re_theta(10.0, 0.67)))


def test_block_sandwich_equals_the_dense_formula():
    # Two cases, straight line through the origin: compare with R, H formed whole.
    rng = np.random.default_rng(12)
    x = np.concatenate([np.linspace(0.1, 1.0, 30), np.linspace(0.2, 2.0, 20)])
    y = 1.5 * x + 0.05 * rng.standard_normal(50)
    yy = [np.linspace(0, 3, 30), np.linspace(0, 2, 20)]
    blocks = [np.exp(-0.5 * (v[:, None] - v[None, :]) ** 2 / 0.3**2) for v in yy]
    params, res, dof = fits.least_squares_fit(lambda p: y - p[0] * x, [1.0], ["s"], blocks)
    r = np.zeros((50, 50))
    r[:30, :30], r[30:, 30:] = blocks
    jac = -x[:, None]
    bread = np.linalg.inv(jac.T @ jac)
    m = (np.eye(50) - jac @ bread @ jac.T) @ r
    s2 = np.sum(res**2) / np.trace(m)
    var = s2 * (bread @ jac.T @ r @ jac @ bread)[0, 0]
    assert dof == pytest.approx(np.trace(m) ** 2 / np.trace(m @ m), rel=1e-10)
    assert params["s"].stderr == pytest.approx(np.sqrt(var), rel=1e-8)  # finite-difference J
