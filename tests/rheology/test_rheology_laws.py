"""Laws of bedload.rheology.laws: identities between them and the paper's published points."""

import math

import numpy as np
import pytest

from bedload.rheology import laws

PHI = np.linspace(0.01, 0.6, 60)
GRANULAR = {"phi_c": 0.615, "b": 0.7, "mu1": 0.23, "mu2": 0.75, "sqrt_k0": 0.18}


# --- published points, from closed forms written here ---------------------------------------


@pytest.mark.parametrize("re_p, theta, published", [(0.1, 0.22, 0.83), (1.0, 0.67, 1.76),
                                                    (10.0, 0.67, 3.15)])
def test_beta_scaling_published_points(re_p, theta, published):
    by_hand = 0.565 + 0.85 * (2.5 * theta * math.sqrt(re_p)) ** (2.0 / 3.0)
    value = float(laws.beta_from_re_theta(re_p, theta))
    assert value == pytest.approx(by_hand, rel=1e-14)
    assert abs(value - published) <= 0.005  # published to two decimals


def test_gibilaro_published_point():
    # Appendix B: eta_f,eq = 1.84 eta_f at phi = 0.3 for beta = 1.71
    assert float(laws.gibilaro(0.3, 1.71)) == pytest.approx(0.7 ** -1.71, rel=1e-14)
    assert abs(float(laws.gibilaro(0.3, 1.71)) - 1.84) <= 0.005
    assert float(laws.gibilaro(0.3)) == pytest.approx(0.7 ** -2.8)


def test_flbc_two_readings_at_phi_03():
    beta = 0.565 + 0.85 * (2.5 * 0.67) ** (2.0 / 3.0)
    mu = 0.23 + 0.52 * (0.615 - 0.3) / (0.615 - (1 - 0.7 * 0.18) * 0.3)
    viscous = (0.7 * 0.3 / 0.315) ** 2
    inertial = 0.3 / 0.315
    equations = 0.7 ** -beta + mu * (viscous + inertial)
    table = 0.7 ** -beta + mu * viscous + inertial
    assert float(laws.model_flbc(0.3, beta)) == pytest.approx(equations, rel=1e-13)
    assert float(laws.model_flbc(0.3, beta, reading="table")) == pytest.approx(table, rel=1e-13)
    # the two readings evaluated by hand from eqs. (55)+(57) and from Table II
    assert abs(equations - 2.85) <= 0.005 and abs(table - 3.14) <= 0.005


def test_mixing_length_range_of_table_one():
    # Sec. IV B 1: 0.4 <~ l_g/d <~ 3 over the cases of Table I (Ga from 0.39 to 9.5)
    lg = laws.mixing_length(np.array([0.39, 9.5]))
    by_hand = math.sqrt(0.85 / 0.565) * 2.5 ** (1 / 3) * np.array([0.39, 9.5]) ** (-2 / 3)
    np.testing.assert_allclose(lg, by_hand, rtol=1e-14)
    assert abs(lg[1] - 0.4) <= 0.05 and abs(lg[0] - 3.0) <= 0.5


def test_simple_closed_forms():
    np.testing.assert_allclose(laws.einstein(PHI), 1 + 2.5 * PHI)
    np.testing.assert_allclose(laws.batchelor_green(PHI), 1 + 2.5 * PHI + 7.6 * PHI**2)
    np.testing.assert_allclose(laws.krieger_dougherty(PHI, 0.62),
                               (1 - PHI / 0.62) ** (-2.5 * 0.62))
    np.testing.assert_allclose(laws.boyer_fluid_viscosity(PHI), 1 + 2.5 * PHI / (1 - PHI / 0.615))
    np.testing.assert_allclose(laws.suspension_friction(0.01), 0.01 + 2.5 * 0.585 * 0.1)
    np.testing.assert_allclose(laws.richardson_zaki_coefficient(PHI),
                               18 * PHI / (1 - PHI) ** 2.65)
    assert np.isinf(laws.krieger_dougherty(0.62, 0.62))
    assert np.isinf(laws.krieger_dougherty(0.7, 0.62))


# --- identities between the laws ----------------------------------------------------------


def test_eq39_is_eq38_after_inverse_of_eq37():
    rng = np.random.default_rng(3)
    for _ in range(20):
        g = {"phi_c": rng.uniform(0.55, 0.65), "b": rng.uniform(0.3, 1.5),
             "mu1": rng.uniform(0.1, 0.4), "mu2": rng.uniform(0.5, 1.0),
             "sqrt_k0": rng.uniform(0.05, 0.5)}
        phi = np.linspace(0.02, 0.999 * g["phi_c"], 50)
        k = laws.k_of_phi(phi, g["phi_c"], g["b"])
        np.testing.assert_allclose(laws.phi_of_k(k, g["phi_c"], g["b"]), phi, rtol=1e-12)
        via_k = laws.mu_of_k(k, g["mu1"], g["mu2"], g["sqrt_k0"])
        np.testing.assert_allclose(laws.mu_of_phi(phi, **g), via_k, rtol=1e-12)


def test_mu_of_k_limits():
    assert float(laws.mu_of_k(0.0)) == pytest.approx(0.23)
    assert float(laws.mu_of_k(1e12)) == pytest.approx(0.75, rel=1e-5)
    # sqrt(K) = sqrt(K0): halfway between mu1 and mu2
    assert float(laws.mu_of_k(0.18**2)) == pytest.approx(0.5 * (0.23 + 0.75))


def test_three_forms_of_eq51_agree():
    re_p, theta = np.meshgrid([0.1, 0.3, 1.0, 3.0, 10.0], [0.11, 0.22, 0.4, 0.67])
    ga = laws.galileo(re_p, theta)
    first = laws.beta_from_re_theta(re_p, theta)
    np.testing.assert_allclose(laws.beta_from_theta_ga(theta, ga), first, rtol=1e-13)
    np.testing.assert_allclose(laws.beta_from_re_ga(re_p, ga), first, rtol=1e-13)
    np.testing.assert_allclose(0.565 + 0.85 * laws.beta_scaling_variable(re_p, theta), first,
                               rtol=1e-13)


def test_eq52_forms_agree_and_are_the_small_phi_limit_of_eq32():
    re_p, theta = 1.0, 0.67
    beta = laws.beta_from_re_theta(re_p, theta)
    lg = laws.mixing_length(laws.galileo(re_p, theta))
    np.testing.assert_allclose(laws.fluid_viscosity_small_phi_lg(PHI, re_p, lg),
                               laws.fluid_viscosity_small_phi(PHI, beta), rtol=1e-13)
    for phi in (1e-2, 1e-3):
        gap = float(laws.gibilaro(phi, beta) - laws.fluid_viscosity_small_phi(phi, beta))
        assert gap == pytest.approx(0.5 * beta * (beta + 1) * phi**2, rel=0.05)


def test_k_number_two_forms_agree():
    rng = np.random.default_rng(1)
    gamma_dot, pressure = rng.uniform(0.1, 5, 30), rng.uniform(0.01, 2, 30)
    d, rho_f, rho_p, eta_f = 2e-3, 1000.0, 2500.0, 1e-2
    i = laws.inertial_number(gamma_dot, pressure, d, rho_p)
    j = laws.viscous_number(gamma_dot, pressure, eta_f)
    np.testing.assert_allclose(i, gamma_dot * d / np.sqrt(pressure / rho_p))
    np.testing.assert_allclose(j, gamma_dot * eta_f / pressure)
    re_local = rho_f * gamma_dot * d**2 / eta_f
    np.testing.assert_allclose(laws.k_number(j, i),
                               laws.k_number_from_reynolds(j, re_local, rho_p / rho_f), rtol=1e-12)


def test_eq41_is_eq40_with_the_pressure_of_eq37():
    phi = np.linspace(0.05, 0.6, 30)
    re_local, r, alpha, eta_f, gamma_dot = 0.7, 2.5, 0.635, 0.01, 3.0
    k = laws.k_of_phi(phi)
    j = k / (1 + alpha * r * re_local)  # eq. (36) in its Reynolds form
    pressure = gamma_dot * eta_f / j  # eq. (35)
    eta_p = laws.granular_viscosity(laws.mu_of_phi(phi), pressure, gamma_dot)
    np.testing.assert_allclose(laws.granular_viscosity_of_phi(phi, re_local, r) * eta_f, eta_p,
                               rtol=1e-12)


def test_coulomb_round_trip():
    mu, pressure = np.array([0.3, 0.5]), np.array([2.0, 4.0])
    np.testing.assert_allclose(laws.friction_coefficient(laws.coulomb_shear_stress(mu, pressure),
                                                         pressure), mu)


def test_table_two_models_are_eq55_with_their_F():
    beta = 1.76
    mu = laws.mu_of_phi(PHI, **GRANULAR)
    np.testing.assert_allclose(
        laws.model_f(PHI, 1.0, beta),
        (1 - PHI) ** -beta + mu * (1 + 0.635 * 2.5) * (0.7 * PHI / (0.615 - PHI)) ** 2)
    np.testing.assert_allclose(
        laws.model_flbc(PHI, beta),
        (1 - PHI) ** -beta + mu * ((0.7 * PHI / (0.615 - PHI)) ** 2 + PHI / (0.615 - PHI)))
    fluid = 1 + 2.5 * PHI / (1 - PHI / 0.615)
    np.testing.assert_allclose(laws.model_bgp(PHI),
                               fluid + mu * (0.7 * PHI / (0.615 - PHI)) ** 2)
    np.testing.assert_allclose(laws.model_bgp(PHI, reading="table"),
                               fluid + mu * (PHI / (0.615 - PHI)) ** 2)
    # eta^BGP is eq. (56) at Re_p = 0 with Boyer's fluid part (text of Sec. IV B 4)
    np.testing.assert_allclose(laws.model_bgp(PHI),
                               fluid + mu * laws.pressure_ratio_eq56(PHI, 0.0))
    np.testing.assert_allclose(laws.model_kd(PHI), laws.krieger_dougherty(PHI, 0.62))
    with pytest.raises(ValueError):
        laws.model_flbc(PHI, beta, reading="tabel")
    with pytest.raises(ValueError):
        laws.model_bgp(PHI, reading="figure")


def test_mixture_friction_is_eq55_over_F():
    beta = 1.76
    pressure = laws.pressure_ratio_eq57(PHI)
    mu_p = laws.mu_of_phi(PHI)
    mu_m = laws.mixture_friction(laws.gibilaro(PHI, beta), pressure, mu_p)
    np.testing.assert_allclose(mu_m * pressure, laws.model_flbc(PHI, beta), rtol=1e-12)


def test_suspension_friction_contact_option():
    j = np.logspace(-4, 0, 9)
    base = laws.suspension_friction(j)
    full = laws.suspension_friction(j, include_contact=True)
    contact = 0.32 + (0.7 - 0.32) / (1 + 0.005 / j)
    np.testing.assert_allclose(full - base, contact, rtol=1e-12)


def test_richardson_zaki_c1_with_stokes_velocity_is_c2():
    phi, slip = np.linspace(0.05, 0.55, 11), 0.3
    rho_f, r, g, d, eta_f, shear = 1000.0, 2.5, 9.81, 1e-3, 0.05, 4.0
    delta_rho = (r - 1) * rho_f
    v_s = delta_rho * g * d**2 / (18 * eta_f)
    drag = laws.richardson_zaki_drag(phi, slip, delta_rho, g, v_s)
    scaled = drag / (eta_f * shear / d)
    np.testing.assert_allclose(scaled, laws.richardson_zaki_coefficient(phi) * slip / (shear * d),
                               rtol=1e-12)


def test_einstein_is_the_dilute_limit_of_krieger_dougherty():
    for phi in (1e-3, 1e-4):
        assert float(laws.krieger_dougherty(phi) - laws.einstein(phi)) == pytest.approx(
            0.5 * 2.5 * (2.5 * 0.62 + 1) / 0.62 * phi**2, rel=0.01)


def test_laws_are_vectorised():
    phi = np.full((3, 4), 0.3)
    for func in (laws.einstein, laws.batchelor_green, laws.krieger_dougherty, laws.gibilaro,
                 laws.mu_of_phi, laws.k_of_phi, laws.pressure_ratio_eq57, laws.model_bgp):
        assert func(phi).shape == (3, 4)
    assert laws.model_flbc(phi, np.full((3, 4), 1.7)).shape == (3, 4)


def test_granular_parameter_sets():
    assert laws.GRANULAR_ALL_CASES == laws.GranularParams(0.615, 0.7, 0.23, 0.75, 0.18)
    case_a = laws.GRANULAR_CASE_A
    assert (case_a.mu2, case_a.sqrt_k0) == (0.8, 0.15)
    np.testing.assert_allclose(case_a.mu_of_phi(PHI), laws.mu_of_phi(PHI, 0.615, 0.7, 0.23, 0.8,
                                                                      0.15))
    np.testing.assert_allclose(
        laws.model_flbc(PHI, 1.7, granular=case_a),
        (1 - PHI) ** -1.7 + case_a.mu_of_phi(PHI) * laws.pressure_ratio_eq57(PHI))
