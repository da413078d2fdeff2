"""Derived numbers against closed forms and the paper's published values (Table I, Sec. II)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bedload import scaling

# Table I of Fry et al. (2024): (Re_p, θ) -> Ga as printed (two significant figures).
TABLE_I_GA = {
    (10, 0.11): 9.5,
    (0.1, 0.22): 0.67, (1, 0.22): 2.1, (10, 0.22): 6.7,
    (0.1, 0.33): 0.55, (1, 0.33): 1.7, (10, 0.33): 5.5,
    (0.1, 0.4): 0.50, (1, 0.4): 1.6, (10, 0.4): 5.0,
    (0.1, 0.5): 0.45, (1, 0.5): 1.4, (10, 0.5): 4.5,
    (0.1, 0.67): 0.39, (1, 0.67): 1.2, (10, 0.67): 3.9,
}


@pytest.mark.parametrize(("case", "ga"), TABLE_I_GA.items())
def test_galileo_and_stokes_match_table_one(case, ga):
    re_p, theta = case
    numbers = scaling.Dimensionless(2.5, re_p, theta)
    # Table I rounds Ga to two significant figures
    assert numbers.galileo == pytest.approx(ga, abs=0.051 * 10 ** math.floor(math.log10(ga)))
    assert numbers.stokes == pytest.approx({0.1: 0.25, 1: 2.5, 10: 25}[re_p])


def test_reference_case_numbers():
    numbers = scaling.Dimensionless(2.5, 1.0, 0.67)
    assert numbers.galileo == pytest.approx(1.22, abs=0.005)  # Fig. 2 caption
    assert numbers.settling_velocity == pytest.approx(1 / (18 * 0.67))
    assert numbers.viscosity == 1.0
    # θ = η_f Γ̇ / ((ρ_p − ρ_f) g d) with ρ_f = Γ̇ = d = 1
    assert numbers.viscosity / ((2.5 - 1) * numbers.gravity) == pytest.approx(0.67)


def test_dimensional_conversion_silica_in_water():
    rho_f, eta_f, g, d, rho_p, shear = 1000.0, 1e-3, 9.81, 2e-4, 2500.0, 40.0
    numbers = scaling.dimensionless_from_dimensional(rho_f, eta_f, g, d, rho_p, shear)
    assert numbers.density_ratio == pytest.approx(2.5)
    assert numbers.reynolds == pytest.approx(rho_f * shear * d * d / eta_f)
    assert numbers.shields == pytest.approx(eta_f * shear / (1500.0 * g * d))
    ga = math.sqrt(g * d**3 * rho_f * (rho_p - rho_f)) / eta_f
    assert numbers.galileo == pytest.approx(ga)
    v_s = (rho_p - rho_f) * g * d**2 / (18 * eta_f)
    assert numbers.settling_velocity == pytest.approx(v_s / (shear * d))


def test_wall_speed_and_bulk_reynolds_of_the_paper():
    # Sec. II C: top wall at Γ̇ L_y/2 = 10 Γ̇ d, Re_B = ρ_f Γ̇ L_y²/(8 η_f) = 50 Re_p
    assert scaling.top_wall_speed(1.0, 10.0) == 10.0
    assert scaling.shear_rate_from_wall_speed(10.0, 10.0) == 1.0
    for re_p in (0.1, 1.0, 10.0):
        assert scaling.bulk_reynolds(re_p, 10.0) == pytest.approx(re_p * 20.0**2 / 8)


def test_dem_steps_match_the_design_estimates():
    # the paper's run length, 1300/Γ̇, takes about 6.5e7 DEM steps at Re_p = 1 and 3.6e8 at
    # Re_p = 0.1, θ = 0.22 (Δt_DEM = t_col/50)
    for (re_p, theta), expected, tol in (((1.0, 0.67), 6.5e7, 0.05), ((0.1, 0.22), 3.6e8, 0.02)):
        g = scaling.Dimensionless(2.5, re_p, theta).gravity
        dt = scaling.dem_time_step(scaling.collision_time(g, 1.0, 1e-3), 50)
        assert 1300 / dt == pytest.approx(expected, rel=tol)


@pytest.mark.parametrize("restitution", [0.3, 0.7, 0.95])
def test_contact_parameters_give_collision_time_and_restitution(restitution):
    """Integrate m x'' = −k x − γ x' from contact to separation and measure t_col and e."""
    t_col, mass = 2e-3, 0.7
    k, gamma = scaling.contact_parameters(restitution, t_col, mass)

    def rhs(t, y):
        return [y[1], (-k * y[0] - gamma * y[1]) / mass]

    def separation(t, y):
        return y[0]

    separation.terminal = True
    separation.direction = -1
    sol = solve_ivp(rhs, (0, 10 * t_col), [0.0, 1.0], events=separation, rtol=1e-10, atol=1e-14,
                    first_step=t_col * 1e-6)
    # the event at t = 0 is an upward crossing; the first downward crossing ends the contact
    t_end = sol.t_events[0][0]
    assert t_end == pytest.approx(t_col, rel=1e-6)
    assert -sol.y_events[0][0][1] == pytest.approx(restitution, rel=1e-6)


def test_mean_cube_of_uniform_dispersion():
    x = np.linspace(0.9, 1.1, 200001)
    assert scaling.mean_cube_uniform(0.1) == pytest.approx(np.mean(x**3), rel=1e-6)
