"""Least-squares fits of the rheological laws to profiles, with 95 % confidence intervals.

Each fit takes the points of one or several profiles files inside a window of phi (and of K
for the granular laws), always dropping the static zone (``static`` flag, y <~ h_bed - 4d in
the paper) and the points within reach of the walls (``near_wall``). Inside the window every
variable the fit uses must be finite (and positive where the fit works in log space): a NaN,
an empty window or too few points raise a ``BedloadError``, never a silent fit.

Uncertainty. Neighbouring points of a profile are not independent: the Gaussian kernel of
eq. (11), of standard deviation h_g/sqrt(2), correlates the noise of points closer than a
few h_g; kernel-smoothed noise has the Gaussian autocorrelation R_ij = exp(-(y_i - y_j)^2 /
(2 l^2)) with l = h_g (``correlation_length``; 0 treats points as independent). The point
estimate is ordinary least squares; its covariance is the sandwich
cov = s^2 (J^T J)^-1 J^T R J (J^T J)^-1, with the noise variance s^2 = RSS / tr((I - H) R)
estimated without bias from the residuals (H the hat matrix) and Satterthwaite's degrees of
freedom nu = tr((I - H) R)^2 / tr(((I - H) R)^2); the interval is value +- t_{0.975, nu}
sqrt(cov_ii) (Wald, linearised at the optimum). Cases are independent (R block diagonal).
With R = I this is the textbook least-squares interval with n - p degrees of freedom. The
coverage of these intervals is checked on synthetic profiles with kernel-correlated noise
(tests/rheology/test_rheology_fits.py, validation case ``rheology_parameter_recovery``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize, stats

from bedload.errors import BedloadError
from bedload.rheology import laws
from bedload.rheology.profiles import Profiles

CONFIDENCE = 0.95
#: Correlation length of kernel-smoothed noise, in units of h_g (see module doc).
CORRELATION_LENGTH_PER_HG = 1.0

#: Default windows (documented in docs/rheology.md).
BETA_PHI = (0.01, 0.5)  # the paper fits beta on phi <= 0.5 (Appendix A)
PHI_M_PHI = (0.01, 0.6)  # Krieger-Dougherty: all the moving layer below the static zone
GRANULAR_PHI = (0.1, 1.0)  # eq. (37) holds for phi >= 0.1 (Sec. IV B 2)
GRANULAR_K = (1.0e-5, 25.0)  # static zone K <~ 1e-5; eq. (37) holds up to K ~ 25


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter with its standard error and 95 % confidence interval."""

    name: str
    value: float
    stderr: float
    ci_low: float
    ci_high: float

    def to_json(self) -> dict[str, float]:
        return {"value": self.value, "stderr": self.stderr,
                "ci_low": self.ci_low, "ci_high": self.ci_high}


@dataclass(frozen=True)
class FitResult:
    """A fit: parameters, the points it used, its residuals and its window.

    ``x`` is the abscissa of each residual (phi, K, or (r theta sqrt(Re_p))^(2/3) for the
    beta scaling); ``residuals`` are data minus model in ``residual_space``.
    """

    fit: str
    law: str
    parameters: dict[str, Parameter]
    n_points: int
    n_eff: float
    dof: float
    residual_rms: float
    residual_space: str
    window: dict[str, list[float]]
    excluded: dict[str, int]
    x: np.ndarray = field(repr=False)
    residuals: np.ndarray = field(repr=False)

    def __getitem__(self, name: str) -> Parameter:
        return self.parameters[name]

    def value(self, name: str) -> float:
        return self.parameters[name].value

    def to_json(self) -> dict[str, Any]:
        return {
            "law": self.law,
            "parameters": {k: p.to_json() for k, p in self.parameters.items()},
            "n_points": self.n_points,
            "n_eff": self.n_eff,
            "dof": self.dof,
            "residual_rms": self.residual_rms,
            "residual_space": self.residual_space,
            "range": self.window,
            "excluded": self.excluded,
            "residuals": self.residuals.tolist(),
        }


@dataclass(frozen=True)
class Points:
    """Points of one or several profiles inside a fit's window, with their noise correlation."""

    columns: dict[str, np.ndarray]
    correlation: list[np.ndarray]  # diagonal blocks of R, one per case
    excluded: dict[str, int]


def _correlation_length(profiles: Profiles, correlation_length: float | None) -> float:
    if correlation_length is not None:
        if correlation_length < 0:
            raise BedloadError("correlation length must be >= 0")
        return float(correlation_length)
    if profiles.hg is None:
        raise BedloadError(
            f"{profiles.source}: no 'hg' attribute to set the correlation length of the points; "
            "give it explicitly (correlation_length=..., --correlation-length)"
        )
    return CORRELATION_LENGTH_PER_HG * profiles.hg


def _select_one(
    profiles: Profiles,
    names: Sequence[str],
    purpose: str,
    phi_range: tuple[float, float],
    k_range: tuple[float, float] | None,
    positive: Sequence[str],
    correlation_length: float | None,
) -> Points:
    phi = profiles.get("phi", purpose)
    static = profiles.get("static", purpose)
    near_wall = profiles.get("near_wall", purpose)
    moving = ~static & ~near_wall
    if not np.all(np.isfinite(phi[moving])):
        raise BedloadError(f"{profiles.source}: phi has non-finite values outside the static zone")
    window = moving & (phi >= phi_range[0]) & (phi <= phi_range[1])
    columns = {name: profiles.get(name, purpose) for name in names}
    for name, values in columns.items():
        bad = int(np.count_nonzero(~np.isfinite(values[window])))
        if bad:
            raise BedloadError(
                f"{profiles.source}: {bad} non-finite value(s) of {name} in the {purpose} window "
                f"phi in [{phi_range[0]:g}, {phi_range[1]:g}] (outside the static zone)"
            )
    if k_range is not None:
        k = columns["K"]
        window &= (k >= k_range[0]) & (k <= k_range[1])
    for name in positive:
        bad = int(np.count_nonzero(columns[name][window] <= 0))
        if bad:
            raise BedloadError(
                f"{profiles.source}: {bad} non-positive value(s) of {name} in the {purpose} window"
            )
    length = _correlation_length(profiles, correlation_length)
    y = profiles.y[window]
    if length > 0:
        correlation = np.exp(-0.5 * ((y[:, None] - y[None, :]) / length) ** 2)
    else:
        correlation = np.eye(y.size)
    excluded = {"static": int(np.count_nonzero(static)),
                "near_wall": int(np.count_nonzero(near_wall & ~static)),
                "outside_range": int(np.count_nonzero(moving & ~window))}
    return Points({k: v[window] for k, v in columns.items()}, [correlation], excluded)


def select_points(
    cases: Profiles | Sequence[Profiles],
    names: Sequence[str],
    purpose: str,
    phi_range: tuple[float, float],
    k_range: tuple[float, float] | None = None,
    positive: Sequence[str] = (),
    correlation_length: float | None = None,
) -> Points:
    """Points of one or several cases inside the window, static zone and walls excluded."""
    if isinstance(cases, Profiles):
        cases = [cases]
    if not cases:
        raise BedloadError(f"{purpose}: no profiles given")
    if phi_range[0] > phi_range[1]:
        raise BedloadError(f"{purpose}: empty phi range [{phi_range[0]:g}, {phi_range[1]:g}]")
    if k_range is not None and k_range[0] > k_range[1]:
        raise BedloadError(f"{purpose}: empty K range [{k_range[0]:g}, {k_range[1]:g}]")
    parts = [_select_one(p, names, purpose, phi_range, k_range, positive, correlation_length)
             for p in cases]
    columns = {name: np.concatenate([p.columns[name] for p in parts]) for name in names}
    excluded = {k: sum(p.excluded[k] for p in parts) for k in parts[0].excluded}
    if columns[names[0]].size == 0:
        where = ", ".join(p.source for p in cases)
        k_text = "" if k_range is None else f", K in [{k_range[0]:g}, {k_range[1]:g}]"
        raise BedloadError(
            f"{where}: no point in the {purpose} window phi in [{phi_range[0]:g}, "
            f"{phi_range[1]:g}]{k_text} ({excluded['static']} static and "
            f"{excluded['near_wall']} near-wall points excluded)"
        )
    return Points(columns, [block for p in parts for block in p.correlation], excluded)


def least_squares_fit(
    residual: Callable[[np.ndarray], np.ndarray],
    p0: Sequence[float],
    names: Sequence[str],
    correlation: Sequence[np.ndarray] | None = None,
    bounds: tuple[Sequence[float], Sequence[float]] | None = None,
    purpose: str = "fit",
) -> tuple[dict[str, Parameter], np.ndarray, float]:
    """Minimise sum(residual(p)^2); Wald intervals from the sandwich covariance (module doc).

    ``correlation`` lists the diagonal blocks of the correlation matrix R of the residuals'
    noise, in the order of the residuals (identity if None); R is never formed whole.
    Returns (parameters, residuals at the optimum, degrees of freedom).
    """
    p0 = np.asarray(p0, dtype=np.float64)
    n_par = p0.size
    n = residual(p0).size
    if n < n_par + 2:
        raise BedloadError(
            f"{purpose}: too few points ({n} for {n_par} parameters); widen the range"
        )
    lo, hi = bounds if bounds is not None else ([-np.inf] * n_par, [np.inf] * n_par)
    solution = optimize.least_squares(residual, p0, jac="3-point", bounds=(lo, hi), method="trf",
                                       x_scale="jac")
    if not solution.success or not np.all(np.isfinite(solution.fun)):
        raise BedloadError(f"{purpose}: least squares did not converge ({solution.message})")
    jac = solution.jac
    _, singular, vt = np.linalg.svd(jac, full_matrices=False)
    if singular[-1] <= singular[0] * 1e-10:
        raise BedloadError(f"{purpose}: parameters not identifiable from these points")
    bread = (vt.T / singular**2) @ vt  # (J^T J)^-1
    blocks = [np.eye(n)] if correlation is None else list(correlation)
    if sum(b.shape[0] for b in blocks) != n:
        raise ValueError("correlation blocks do not match the number of residuals")
    starts = np.cumsum([0] + [b.shape[0] for b in blocks])
    r_jac = np.vstack([b @ jac[i:j] for b, i, j in zip(blocks, starts[:-1], starts[1:], strict=False)])
    meat = jac.T @ r_jac  # J^T R J
    a_meat = bread @ meat
    # tr((I - H) R) and tr(((I - H) R)^2), with H = J (J^T J)^-1 J^T and R symmetric
    trace1 = sum(float(np.trace(b)) for b in blocks) - float(np.trace(a_meat))
    trace2 = (sum(float(np.sum(b * b)) for b in blocks)
              - 2.0 * float(np.trace(bread @ (r_jac.T @ r_jac)))
              + float(np.trace(a_meat @ a_meat)))
    dof = trace1**2 / trace2 if trace2 > 0 else 0.0
    if dof < 1.0:
        raise BedloadError(
            f"{purpose}: too few independent points ({n} points, {dof:.2f} degrees of freedom "
            f"for {n_par} parameters); widen the range or lower the correlation length"
        )
    rss = float(np.sum(solution.fun**2))
    cov = rss / trace1 * (a_meat @ bread)
    t = float(stats.t.ppf(0.5 + CONFIDENCE / 2.0, dof))
    params = {}
    for i, name in enumerate(names):
        value = float(solution.x[i])
        err = float(math.sqrt(max(cov[i, i], 0.0)))
        params[name] = Parameter(name, value, err, value - t * err, value + t * err)
    return params, np.asarray(solution.fun), dof


def _result(fit: str, law: str, points: Points, x: np.ndarray, params: dict[str, Parameter],
            res: np.ndarray, dof: float, space: str, window: dict[str, list[float]]) -> FitResult:
    return FitResult(fit, law, params, int(res.size), dof + len(params), dof,
                     float(np.sqrt(np.mean(res**2))), space, window, points.excluded, x, res)


def fit_beta(
    cases: Profiles | Sequence[Profiles],
    phi_range: tuple[float, float] = BETA_PHI,
    correlation_length: float | None = None,
) -> FitResult:
    """beta of eq. (32), eta_f,eq/eta_f = (1 - phi)^-beta, fitted in log space (Fig. 8a-b).

    ln(eta_f,eq/eta_f) = -beta ln(1 - phi): the paper's confidence bands are geometric, so the
    noise is taken multiplicative. Uses ``phi`` and ``eta_eq_f`` (from gamma_dot of the
    volume-weighted velocity, eq. 50).
    """
    purpose = "beta fit"
    pts = select_points(cases, ("phi", "eta_eq_f"), purpose, phi_range, positive=("eta_eq_f",),
                        correlation_length=correlation_length)
    phi, log_eta = pts.columns["phi"], np.log(pts.columns["eta_eq_f"])
    x = -np.log1p(-phi)
    params, res, dof = least_squares_fit(lambda p: log_eta - p[0] * x, [1.0], ["beta"],
                                         pts.correlation, purpose=purpose)
    return _result("beta", "eq. (32)", pts, phi, params, res, dof, "log eta_eq_f",
                   {"phi": list(phi_range)})


def fit_phi_m(
    cases: Profiles | Sequence[Profiles],
    phi_range: tuple[float, float] = PHI_M_PHI,
    correlation_length: float | None = None,
) -> FitResult:
    """phi_m of Krieger & Dougherty, eq. (30), fitted to eta_eq_m in log space (Fig. 14b)."""
    purpose = "phi_m fit"
    pts = select_points(cases, ("phi", "eta_eq_m"), purpose, phi_range, positive=("eta_eq_m",),
                        correlation_length=correlation_length)
    phi, log_eta = pts.columns["phi"], np.log(pts.columns["eta_eq_m"])
    floor = float(np.max(phi)) * (1.0 + 1e-9) + 1e-12

    def residual(p: np.ndarray) -> np.ndarray:
        return log_eta + 2.5 * p[0] * np.log1p(-phi / p[0])

    params, res, dof = least_squares_fit(residual, [max(0.62, floor * 1.01)], ["phi_m"],
                                         pts.correlation, bounds=([floor], [1.0]), purpose=purpose)
    return _result("phi_m", "eq. (30)", pts, phi, params, res, dof, "log eta_eq_m",
                   {"phi": list(phi_range)})


def fit_phi_k(
    cases: Profiles | Sequence[Profiles],
    phi_range: tuple[float, float] = GRANULAR_PHI,
    k_range: tuple[float, float] = GRANULAR_K,
    correlation_length: float | None = None,
) -> FitResult:
    """(phi_c, b) of eq. (37), phi = phi_c / (1 + b sqrt(K)), residuals in phi (Figs. 10a, 11a)."""
    purpose = "phi(K) fit"
    pts = select_points(cases, ("phi", "K"), purpose, phi_range, k_range, positive=("K",),
                        correlation_length=correlation_length)
    phi, sk = pts.columns["phi"], np.sqrt(pts.columns["K"])
    params, res, dof = least_squares_fit(
        lambda p: phi - p[0] / (1.0 + p[1] * sk), [0.6, 1.0], ["phi_c", "b"], pts.correlation,
        bounds=([1e-6, 1e-6], [1.0, 100.0]), purpose=purpose)
    return _result("phi_k", "eq. (37)", pts, pts.columns["K"], params, res, dof, "phi",
                   {"phi": list(phi_range), "K": list(k_range)})


def fit_mu_k(
    cases: Profiles | Sequence[Profiles],
    phi_range: tuple[float, float] = GRANULAR_PHI,
    k_range: tuple[float, float] = GRANULAR_K,
    correlation_length: float | None = None,
) -> FitResult:
    """(mu1, mu2, sqrt(K0)) of eq. (38), residuals in mu_eq_p (eq. 53; Figs. 10b, 11b)."""
    purpose = "mu(K) fit"
    pts = select_points(cases, ("phi", "K", "mu_eq_p"), purpose, phi_range, k_range,
                        positive=("K",), correlation_length=correlation_length)
    k, mu = pts.columns["K"], pts.columns["mu_eq_p"]
    params, res, dof = least_squares_fit(
        lambda p: mu - laws.mu_of_k(k, p[0], p[1], p[2]), [0.2, 0.8, 0.2],
        ["mu1", "mu2", "sqrt_k0"], pts.correlation,
        bounds=([0.0, 0.0, 1e-6], [5.0, 10.0, 100.0]), purpose=purpose)
    return _result("mu_k", "eq. (38)", pts, k, params, res, dof, "mu_eq_p",
                   {"phi": list(phi_range), "K": list(k_range)})


@dataclass(frozen=True)
class CaseBeta:
    """One case's fitted beta and its control parameters, input of ``fit_beta_scaling``."""

    re_p: float
    theta: float
    r: float
    beta: Parameter


def fit_beta_scaling(cases: Sequence[CaseBeta]) -> FitResult:
    """(beta0, a) of eq. (51) across cases: beta = beta0 + a (r theta sqrt(Re_p))^(2/3) (Fig. 8c).

    Weighted by each case's standard error of beta (weights relative: the scale comes from
    the scatter between cases, n_cases - 2 degrees of freedom).
    """
    purpose = "(beta0, a) fit"
    if len(cases) < 4:
        raise BedloadError(f"{purpose}: needs at least 4 cases, got {len(cases)}")
    x = np.array([laws.beta_scaling_variable(c.re_p, c.theta, c.r) for c in cases])
    beta = np.array([c.beta.value for c in cases])
    err = np.array([c.beta.stderr for c in cases])
    if not np.all(np.isfinite(beta)) or not np.all(np.isfinite(err)):
        raise BedloadError(f"{purpose}: non-finite per-case beta or standard error")
    if np.ptp(x) == 0:
        raise BedloadError(f"{purpose}: all cases share r theta sqrt(Re_p); a is not identifiable")
    weight = 1.0 / np.maximum(err, 1e-12 * max(float(np.max(np.abs(beta))), 1.0))
    weight /= np.mean(weight)
    params, res, dof = least_squares_fit(
        lambda p: (beta - p[0] - p[1] * x) * weight, [0.5, 1.0], ["beta0", "a"],
        purpose=purpose)
    pts = Points({}, [np.eye(len(cases))], {})
    return _result("beta_scaling", "eq. (51)", pts, x, params, res / weight, dof, "beta",
                   {"r_theta_sqrt_Re_p": [float(np.min(x ** 1.5)), float(np.max(x ** 1.5))]})


def mean_of_cases(values: Sequence[float], name: str) -> Parameter:
    """The mean over cases of a parameter fitted per case (phi_m of eq. (30): Fig. 14(b)'s mean
    line) with its 95 % interval, Student's t with n_cases - 1 degrees of freedom: the cases
    are independent runs, and their scatter is the uncertainty of the mean."""
    purpose = f"mean of {name} over cases"
    x = np.asarray(values, dtype=np.float64)
    if x.size < 2:
        raise BedloadError(f"{purpose}: needs at least 2 cases, got {x.size}")
    if not np.all(np.isfinite(x)):
        raise BedloadError(f"{purpose}: non-finite per-case value")
    mean = float(np.mean(x))
    err = float(np.std(x, ddof=1) / math.sqrt(x.size))
    t = float(stats.t.ppf(0.5 + CONFIDENCE / 2.0, x.size - 1))
    return Parameter(name, mean, err, mean - t * err, mean + t * err)
