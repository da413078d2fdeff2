"""Rheological laws of Sec. III D, Sec. IV B, Table II and Appendix C of Fry et al. (2024).

Every function is vectorised (numpy broadcasting) and dimensionless unless its docstring says
otherwise; viscosities are returned divided by the fluid viscosity ``eta_f``. Equation numbers
are the paper's. Where the paper contradicts itself the default follows the equations and a
keyword (``reading="table"`` or ``include_contact=True``) gives the other reading; the choice is
explained in docs/rheology.md.

Published parameter values are collected in ``PAPER``; they are the defaults of the laws.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bedload.data import published_values

Array = NDArray[np.float64]
Reading = Literal["equations", "table"]

#: Values published in the paper (Sec. IV B, Table II, Figs. 8, 10, 11, 13, 14, Appendix C)
#: that belong to no single case, from ``bedload/data/reference/fry_2024_values.csv`` (each row
#: with where the paper prints it); the defaults of the laws.
PAPER: dict[str, float] = {v.key: v.value for v in published_values() if v.re_p is None}


@dataclass(frozen=True)
class GranularParams:
    """Parameters of the granular laws, eqs. (37)-(39); defaults: the all-case fit (Fig. 11)."""

    phi_c: float = PAPER["phi_c"]
    b: float = PAPER["b"]
    mu1: float = PAPER["mu1"]
    mu2: float = PAPER["mu2"]
    sqrt_k0: float = PAPER["sqrt_k0"]

    def mu_of_phi(self, phi: ArrayLike) -> Array:
        """Eq. (39) with these parameters."""
        return mu_of_phi(phi, self.phi_c, self.b, self.mu1, self.mu2, self.sqrt_k0)


#: Fig. 11 (all cases) and Fig. 10 (case Re_p = 1, theta = 0.67) parameters of eqs. (37)-(39).
GRANULAR_ALL_CASES = GranularParams()
GRANULAR_CASE_A = GranularParams(mu2=PAPER["mu2_case_a"], sqrt_k0=PAPER["sqrt_k0_case_a"])

# Contact part of the suspension friction of Boyer et al. (2011), PRL 107, 188301 (their
# fitted values); used only with ``suspension_friction(..., include_contact=True)``.
BOYER_CONTACT = {"mu1": 0.32, "mu2": 0.7, "j0": 0.005}


def _a(x: ArrayLike) -> Array:
    return np.asarray(x, dtype=np.float64)


# --- mixture viscosity of dilute and dense suspensions ------------------------------------


def einstein(phi: ArrayLike) -> Array:
    """Einstein's dilute viscosity, eq. (28): eta_m / eta_f = 1 + (5/2) phi."""
    return 1.0 + 2.5 * _a(phi)


def batchelor_green(phi: ArrayLike) -> Array:
    """Batchelor & Green (1972), eq. (29): eta_m / eta_f = 1 + (5/2) phi + 7.6 phi^2."""
    phi = _a(phi)
    return 1.0 + 2.5 * phi + 7.6 * phi**2


def krieger_dougherty(phi: ArrayLike, phi_m: float = PAPER["phi_m_kd"]) -> Array:
    """Krieger & Dougherty (1959), eq. (30) and Table II row KD.

    eta_m / eta_f = (1 - phi/phi_m)^(-5 phi_m / 2); infinite at and above phi_m.
    """
    phi = _a(phi)
    base = 1.0 - phi / phi_m
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(base > 0.0, np.abs(base) ** (-2.5 * phi_m), np.inf)


def gibilaro(phi: ArrayLike, beta: ArrayLike = PAPER["beta_gibilaro"]) -> Array:
    """Gibilaro et al. (2007) fluid-phase viscosity, eq. (32): eta_f,eq / eta_f = (1 - phi)^-beta.

    The paper keeps the form and fits beta per case (eq. 51); beta = 2.8 is Gibilaro's value.
    """
    return (1.0 - _a(phi)) ** (-_a(beta))


def boyer_fluid_viscosity(phi: ArrayLike, phi_c: float = PAPER["phi_c"]) -> Array:
    """Fluid part of Boyer et al. (2011), Table II row BGP: 1 + (5/2) phi (1 - phi/phi_c)^-1."""
    phi = _a(phi)
    return 1.0 + 2.5 * phi / (1.0 - phi / phi_c)


def boyer_mixture_viscosity(eta_fluid: ArrayLike, eta_granular: ArrayLike) -> Array:
    """Boyer et al. (2011) sum of the phase viscosities, eq. (31): eta_m = eta_f,eq + eta_p,eq."""
    return _a(eta_fluid) + _a(eta_granular)


# --- granular phase: Coulomb friction and the mu(K), phi(K) rheology ----------------------


def coulomb_shear_stress(mu: ArrayLike, pressure: ArrayLike) -> Array:
    """Coulomb-type granular shear stress, eq. (33): Sigma^p_xy = mu^p_eq P^p."""
    return _a(mu) * _a(pressure)


def friction_coefficient(shear_stress: ArrayLike, pressure: ArrayLike) -> Array:
    """Inverse of eq. (33) as used in eq. (53): mu = Sigma_xy / P (P = -Sigma_yy in the paper)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return _a(shear_stress) / _a(pressure)


def inertial_number(
    gamma_dot_p: ArrayLike, pressure: ArrayLike, d: float, rho_p: float
) -> Array:
    """Inertial number, eq. (34): I = |gamma_dot^p| d / sqrt(P^p / rho_p) (dimensional inputs)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(_a(gamma_dot_p)) * d / np.sqrt(_a(pressure) / rho_p)


def viscous_number(gamma_dot_p: ArrayLike, pressure: ArrayLike, eta_f: float) -> Array:
    """Viscous number, eq. (35): J = |gamma_dot^p| eta_f / P^p (dimensional inputs)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(_a(gamma_dot_p)) * eta_f / _a(pressure)


def k_number(j: ArrayLike, i: ArrayLike, alpha: float = PAPER["alpha"]) -> Array:
    """Trulsson et al. (2012) number, eq. (36): K = J + alpha I^2."""
    return _a(j) + alpha * _a(i) ** 2


def k_number_from_reynolds(
    j: ArrayLike, re_local: ArrayLike, r: float, alpha: float = PAPER["alpha"]
) -> Array:
    """Eq. (36) written with the local Reynolds number: K = J (1 + alpha r Re_l^p).

    Re_l^p = rho_f |gamma_dot^p| d^2 / eta_f, so alpha I^2 = J alpha r Re_l^p (Sec. III D).
    """
    return _a(j) * (1.0 + alpha * r * _a(re_local))


def phi_of_k(k: ArrayLike, phi_c: float = PAPER["phi_c"], b: float = PAPER["b"]) -> Array:
    """Volume fraction against K, eq. (37): phi = phi_c / (1 + b sqrt(K))."""
    return phi_c / (1.0 + b * np.sqrt(_a(k)))


def k_of_phi(phi: ArrayLike, phi_c: float = PAPER["phi_c"], b: float = PAPER["b"]) -> Array:
    """Inverse of eq. (37): K = ((phi_c/phi - 1) / b)^2, for 0 < phi <= phi_c."""
    with np.errstate(divide="ignore"):
        return ((phi_c / _a(phi) - 1.0) / b) ** 2


def mu_of_k(
    k: ArrayLike,
    mu1: float = PAPER["mu1"],
    mu2: float = PAPER["mu2"],
    sqrt_k0: float = PAPER["sqrt_k0"],
) -> Array:
    """Effective friction against K, eq. (38): mu = mu1 + (mu2 - mu1) / (1 + sqrt(K0/K)).

    Written as mu1 + (mu2 - mu1) sqrt(K) / (sqrt(K) + sqrt(K0)) so that K = 0 gives mu1.
    """
    sk = np.sqrt(_a(k))
    return mu1 + (mu2 - mu1) * sk / (sk + sqrt_k0)


def mu_of_phi(
    phi: ArrayLike,
    phi_c: float = PAPER["phi_c"],
    b: float = PAPER["b"],
    mu1: float = PAPER["mu1"],
    mu2: float = PAPER["mu2"],
    sqrt_k0: float = PAPER["sqrt_k0"],
) -> Array:
    """Effective friction against phi, eq. (39) (eq. 38 with K eliminated through eq. 37).

    mu = mu1 + (mu2 - mu1)(phi_c - phi) / (phi_c - (1 - b sqrt(K0)) phi); steady state only.
    """
    phi = _a(phi)
    return mu1 + (mu2 - mu1) * (phi_c - phi) / (phi_c - (1.0 - b * sqrt_k0) * phi)


def granular_viscosity(mu: ArrayLike, pressure: ArrayLike, gamma_dot_p: ArrayLike) -> Array:
    """Granular-phase viscosity, eq. (40): eta^p_eq = mu^p_eq P^p / |gamma_dot^p| (dimensional)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return _a(mu) * _a(pressure) / np.abs(_a(gamma_dot_p))


def granular_viscosity_of_phi(
    phi: ArrayLike,
    re_local: ArrayLike,
    r: float,
    alpha: float = PAPER["alpha"],
    granular: GranularParams = GRANULAR_ALL_CASES,
) -> Array:
    """Eq. (41): eta^p_eq / eta_f = (1 + alpha r Re_l^p) mu^p_eq(phi) (b phi / (phi_c - phi))^2.

    It is eq. (40) with P^p / (eta_f |gamma_dot^p|) = 1/J from eqs. (36)-(37).
    """
    pressure = pressure_ratio_viscous(phi, granular.phi_c, granular.b)
    return (1.0 + alpha * r * _a(re_local)) * granular.mu_of_phi(phi) * pressure


# --- fluid phase: the beta scaling and its small-phi limit --------------------------------


def galileo(re_p: ArrayLike, theta: ArrayLike) -> Array:
    """Galileo number of Table I: Ga = sqrt(Re_p / theta)."""
    return np.sqrt(_a(re_p) / _a(theta))


def beta_from_re_theta(
    re_p: ArrayLike,
    theta: ArrayLike,
    r: float = PAPER["r"],
    beta0: float = PAPER["beta0"],
    a: float = PAPER["a"],
) -> Array:
    """Eq. (51), first form: beta = beta0 + a (r theta sqrt(Re_p))^(2/3)."""
    return beta0 + a * (r * _a(theta) * np.sqrt(_a(re_p))) ** (2.0 / 3.0)


def beta_from_theta_ga(
    theta: ArrayLike,
    ga: ArrayLike,
    r: float = PAPER["r"],
    beta0: float = PAPER["beta0"],
    a: float = PAPER["a"],
) -> Array:
    """Eq. (51), second form: beta = beta0 + a r^(2/3) theta Ga^(2/3)."""
    return beta0 + a * r ** (2.0 / 3.0) * _a(theta) * _a(ga) ** (2.0 / 3.0)


def beta_from_re_ga(
    re_p: ArrayLike,
    ga: ArrayLike,
    r: float = PAPER["r"],
    beta0: float = PAPER["beta0"],
    a: float = PAPER["a"],
) -> Array:
    """Eq. (51), third form (the one of Table II): beta = beta0 + a r^(2/3) Re_p Ga^(-4/3)."""
    return beta0 + a * r ** (2.0 / 3.0) * _a(re_p) * _a(ga) ** (-4.0 / 3.0)


def beta_scaling_variable(re_p: ArrayLike, theta: ArrayLike, r: float = PAPER["r"]) -> Array:
    """Fig. 8(c)'s abscissa to the power 2/3: X = (r theta sqrt(Re_p))^(2/3), beta = beta0 + a X."""
    return (r * _a(theta) * np.sqrt(_a(re_p))) ** (2.0 / 3.0)


def mixing_length(
    ga: ArrayLike,
    r: float = PAPER["r"],
    beta0: float = PAPER["beta0"],
    a: float = PAPER["a"],
) -> Array:
    """Length scale of eq. (52) in units of d: l_g / d = sqrt(a / beta0) r^(1/3) Ga^(-2/3)."""
    return np.sqrt(a / beta0) * r ** (1.0 / 3.0) * _a(ga) ** (-2.0 / 3.0)


def fluid_viscosity_small_phi(phi: ArrayLike, beta: ArrayLike) -> Array:
    """Eq. (52), first line: eta_f,eq / eta_f = 1 + beta phi (eq. 32 to first order in phi)."""
    return 1.0 + _a(beta) * _a(phi)


def fluid_viscosity_small_phi_lg(
    phi: ArrayLike, re_p: ArrayLike, lg: ArrayLike, beta0: float = PAPER["beta0"]
) -> Array:
    """Eq. (52), last line: 1 + beta0 phi (1 + (l_g/d)^2 Re_p); l_g/d from ``mixing_length``."""
    return 1.0 + beta0 * _a(phi) * (1.0 + _a(lg) ** 2 * _a(re_p))


# --- mixture models: eq. (55) with F of eqs. (56)-(57), Table II --------------------------


def pressure_ratio_viscous(
    phi: ArrayLike, phi_c: float = PAPER["phi_c"], b: float = PAPER["b"]
) -> Array:
    """(b phi / (phi_c - phi))^2 = 1/K from eq. (37): eq. (56) at Re_p = 0."""
    phi = _a(phi)
    return (b * phi / (phi_c - phi)) ** 2


def pressure_ratio_eq56(
    phi: ArrayLike,
    re_p: ArrayLike,
    r: float = PAPER["r"],
    alpha: float = PAPER["alpha"],
    phi_c: float = PAPER["phi_c"],
    b: float = PAPER["b"],
) -> Array:
    """F of eq. (56): F = P^p/(eta_f gamma_dot) = (1 + alpha r Re_p)(b phi / (phi_c - phi))^2."""
    return (1.0 + alpha * r * _a(re_p)) * pressure_ratio_viscous(phi, phi_c, b)


def pressure_ratio_eq57(
    phi: ArrayLike, phi_c: float = PAPER["phi_c"], b: float = PAPER["b"]
) -> Array:
    """F of eq. (57): F = (b phi / (phi_c - phi))^2 + phi / (phi_c - phi).

    The second term models alpha I^2 J^-1 K^-1, the inertial part measured in Fig. 15.
    """
    phi = _a(phi)
    return pressure_ratio_viscous(phi, phi_c, b) + phi / (phi_c - phi)


def mixture_viscosity_eq55(
    phi: ArrayLike, beta: ArrayLike, pressure_ratio: ArrayLike, mu: ArrayLike
) -> Array:
    """Eq. (55): eta_M / eta_f = (1 - phi)^-beta + mu^p_eq(phi) F(phi)."""
    return gibilaro(phi, beta) + _a(mu) * _a(pressure_ratio)


def model_kd(phi: ArrayLike, phi_m: float = PAPER["phi_m_kd"]) -> Array:
    """Table II row KD: Krieger & Dougherty with phi_m = 0.62 (eq. 30)."""
    return krieger_dougherty(phi, phi_m)


def _check_reading(reading: str) -> str:
    if reading not in ("equations", "table"):
        raise ValueError(f"unknown reading {reading!r}; use 'equations' or 'table'")
    return reading


def model_bgp(
    phi: ArrayLike,
    reading: Reading = "equations",
    granular: GranularParams = GRANULAR_ALL_CASES,
) -> Array:
    """Table II row BGP (Boyer et al. 2011): 1 + (5/2)phi/(1 - phi/phi_c) + mu^p(phi) F.

    ``reading="equations"`` (default): F = F(phi, Re_p = 0) of eq. (56), as the text of
    Sec. IV B 4 defines eta^BGP, i.e. F = (b phi/(phi_c - phi))^2 with b = 0.7.
    ``reading="table"``: F = (phi/(phi_c - phi))^2 as printed in Table II and in Fig. 12's
    caption (b = 1, Boyer et al.'s own phi(J)). mu^p(phi) is eq. (39) with b in both readings.
    """
    b_pressure = {"equations": granular.b, "table": 1.0}[_check_reading(reading)]
    pressure = pressure_ratio_viscous(phi, granular.phi_c, b_pressure)
    return boyer_fluid_viscosity(phi, granular.phi_c) + granular.mu_of_phi(phi) * pressure


def model_f(
    phi: ArrayLike,
    re_p: ArrayLike,
    beta: ArrayLike,
    r: float = PAPER["r"],
    alpha: float = PAPER["alpha"],
    granular: GranularParams = GRANULAR_ALL_CASES,
) -> Array:
    """Table II row F: eq. (55) with F of eq. (56) (the paper's eta^F of Fig. 16c)."""
    pressure = pressure_ratio_eq56(phi, re_p, r, alpha, granular.phi_c, granular.b)
    return mixture_viscosity_eq55(phi, beta, pressure, granular.mu_of_phi(phi))


def model_flbc(
    phi: ArrayLike,
    beta: ArrayLike,
    reading: Reading = "equations",
    granular: GranularParams = GRANULAR_ALL_CASES,
) -> Array:
    """Table II row FLBC: eq. (55) with F of eq. (57) (Fig. 16d, Fig. 13's red line).

    ``reading="equations"`` (default): mu^p(phi) multiplies the whole F of eq. (57), as
    eqs. (55) + (57) say. ``reading="table"``: Table II's granular column, where mu^p(phi)
    multiplies only (b phi/(phi_c - phi))^2 and phi/(phi_c - phi) is added unmultiplied.
    At phi = 0.3, beta = 1.76 the two give about 2.85 and 3.14.
    """
    mu = granular.mu_of_phi(phi)
    phi_c, b = granular.phi_c, granular.b
    if _check_reading(reading) == "equations":
        return mixture_viscosity_eq55(phi, beta, pressure_ratio_eq57(phi, phi_c, b), mu)
    phi = _a(phi)
    return gibilaro(phi, beta) + mu * pressure_ratio_viscous(phi, phi_c, b) + phi / (phi_c - phi)


TABLE_II = ("KD", "BGP", "F", "FLBC")
"""The rows of Table II, in the order of Fig. 16's panels (a)-(d)."""


def table2_models(
    phi: ArrayLike,
    re_p: float,
    beta: float,
    r: float = PAPER["r"],
    alpha: float = PAPER["alpha"],
    granular: GranularParams = GRANULAR_ALL_CASES,
    phi_m: float = PAPER["phi_m_kd"],
) -> dict[str, Array]:
    """eta_M / eta_f of the four rows of Table II (``TABLE_II``) at ``phi`` for one case:
    KD (eq. 30, ``phi_m``), BGP (Boyer et al. 2011, eq. 56 at Re_p = 0), F (eqs. 55-56) and
    FLBC (eqs. 55, 57), with ``beta`` the case's beta (eq. 51 in Table II) and the default
    (equations) reading of each row (docs/rheology.md)."""
    return {"KD": model_kd(phi, phi_m), "BGP": model_bgp(phi, granular=granular),
            "F": model_f(phi, re_p, beta, r, alpha, granular),
            "FLBC": model_flbc(phi, beta, granular=granular)}


# --- mixture friction -----------------------------------------------------------------------


def suspension_friction(
    j: ArrayLike,
    phi_m: float = PAPER["phi_m_suspension"],
    include_contact: bool = False,
) -> Array:
    """Suspension friction of Boyer et al. (2011) as drawn in Fig. 13: mu = J + (5/2) phi_m sqrt(J).

    ``include_contact=True`` adds Boyer et al.'s contact part mu1 + (mu2 - mu1)/(1 + J0/J)
    (their mu1 = 0.32, mu2 = 0.7, J0 = 0.005), which Fig. 13's mu^BGP omits.
    """
    j = _a(j)
    mu = j + 2.5 * phi_m * np.sqrt(j)
    if include_contact:
        c = BOYER_CONTACT
        mu = mu + c["mu1"] + (c["mu2"] - c["mu1"]) * j / (j + c["j0"])
    return mu


def mixture_friction(eta_fluid: ArrayLike, pressure_ratio: ArrayLike, mu_p: ArrayLike) -> Array:
    """Mixture friction of Sec. IV B 4: mu^m = (eta_f,eq/eta_f) / F + mu^p_eq (Fig. 13's red line).

    F = P^p / (eta_f gamma_dot); with F of eq. (57) this is plotted against J = 1/F.
    """
    return _a(eta_fluid) / _a(pressure_ratio) + _a(mu_p)


# --- drag, Appendix C -----------------------------------------------------------------------


def richardson_zaki_drag(
    phi: ArrayLike,
    slip: ArrayLike,
    delta_rho: float,
    g: float,
    v_t: float,
    l: float = PAPER["richardson_zaki_l"],
) -> Array:
    """Richardson & Zaki drag per unit volume, eq. (C1) (dimensional).

    F_D = delta_rho phi g / (V_t (1 - phi)^(l - 2)) (<u>^f - <u>^p), delta_rho = rho_p - rho_f.
    """
    phi = _a(phi)
    return delta_rho * phi * g / (v_t * (1.0 - phi) ** (l - 2.0)) * _a(slip)


def richardson_zaki_coefficient(
    phi: ArrayLike, l: float = PAPER["richardson_zaki_l"]
) -> Array:
    """Phi* of eq. (C2): 18 phi / (1 - phi)^(l - 2), so F_D d / (eta_f Gamma) = Phi* Delta U*.

    Eq. (C1) with the Stokes terminal velocity V_t = delta_rho g d^2 / (18 eta_f); l = 4.65.
    """
    phi = _a(phi)
    return 18.0 * phi / (1.0 - phi) ** (l - 2.0)
