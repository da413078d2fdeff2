"""The virtual-mass stabilisation of the coupling (docs/coupling.md "Stability").

Unit checks of the DEM's integration mass (contacts keep t_col and restitution, gravity acts
on the true mass) and the regression test of the dense-bed instability: the top layer of the demo bed, kicked
vertically, must stop ringing (with the paper's explicit scheme, ``virtual_mass = 0``, it
keeps ringing at the edge of stability).
"""

from __future__ import annotations

import numpy as np
import pytest

from bedload.coupling import VIRTUAL_MASS_COEFFICIENT, CouplingParameters
from bedload.dem.contacts import ContactLaw
from bedload.dem.particles import Particles
from bedload.dem.system import DemSystem
from bedload.dem.walls import FlatWall
from bedload.errors import ConfigError
from bedload.validation.cases.stability_bed import SCHEMES, kicked_layer_response

LAW = ContactLaw(restitution=0.7, t_col=1e-2, kt_ratio=0.2857, friction=0.25)


def falling_grain(gravity: float, virtual: float) -> DemSystem:
    p = Particles(np.array([1.0]), np.array([[0.0, 0.52, 0.0]]), 2.5)
    system = DemSystem(p, LAW, gravity=(0.0, -gravity, 0.0), walls=(FlatWall(0.0),))
    system.set_virtual_mass(np.array([virtual * p.mass[0]]))
    p.velocity[0] = (0.3, -1.0, 0.0)
    p.omega[0] = (0.0, 0.0, 2.0)
    return system


def test_contacts_keep_collision_time_and_restitution_with_a_virtual_mass() -> None:
    """An oblique wall impact with friction: the trajectory is the same for any integration
    mass (stiffness and damping scale with the pair's mass), so t_col and e are kept."""
    runs = []
    for virtual in (0.0, 0.4):
        system = falling_grain(0.0, virtual)
        system.run_steps(200)
        runs.append(system.particles)
    assert runs[1].velocity[0, 1] == pytest.approx(0.7, rel=0.05)  # bounced, e = 0.7
    for name in ("position", "velocity", "omega"):
        np.testing.assert_allclose(getattr(runs[1], name), getattr(runs[0], name), rtol=1e-12,
                                   atol=1e-14)


def test_gravity_acts_on_the_true_mass() -> None:
    """(m + m_v) a = m g + m_v a*: with the estimate a* = g supplied, the grain falls at g."""
    system = falling_grain(9.81, 0.4)
    system.particles.position[0, 1] = 5.0
    m_v = system.virtual_mass[0]
    system.run_steps(10, external_force=np.array([[0.0, -9.81 * m_v, 0.0]]))
    assert system.particles.acceleration[0, 1] == pytest.approx(-9.81, rel=1e-12)
    undriven = falling_grain(9.81, 0.4)
    undriven.particles.position[0, 1] = 5.0
    undriven.run_steps(10)
    assert undriven.particles.acceleration[0, 1] == pytest.approx(-9.81 / 1.4, rel=1e-12)


def test_bedload_scene_defaults_are_the_bedload_scheme() -> None:
    from bedload.coupling import BEDLOAD_SCHEME
    from bedload.scenes import bedload_couette
    from bedload.scenes._ibm_common import IBM_SECTION

    for name in ("forcing_subloops", "subloop_projection"):
        assert bedload_couette.IBM.key(name).default == getattr(BEDLOAD_SCHEME, name)
        assert IBM_SECTION.key(name).default == getattr(CouplingParameters(), name)  # the paper's
    assert (BEDLOAD_SCHEME.forcing_subloops, BEDLOAD_SCHEME.subloop_projection) == (3, True)


def test_virtual_mass_parameter_and_scene_defaults() -> None:
    from bedload.scenes import bedload_couette
    from bedload.scenes._ibm_common import IBM_SECTION

    assert CouplingParameters().virtual_mass == VIRTUAL_MASS_COEFFICIENT
    for section in (bedload_couette.IBM, IBM_SECTION):
        assert section.key("virtual_mass").default == VIRTUAL_MASS_COEFFICIENT
    with pytest.raises(ConfigError):
        CouplingParameters(virtual_mass=-0.5)


def test_kicked_top_layer_oscillation_decays() -> None:
    """Issue 5's mode: the top layer kicked vertically rings with period 2Δt. The paper's
    explicit scheme (virtual_mass = 0, the default) keeps it at ≈ 10 % of the kick for the whole
    16 steps (measured decay 0.995 per step: the edge of stability where other states of the
    same run blew up); the stabilisation with C_v = 1 damps it below 5 % (measured 1.4 %,
    docs/coupling.md). ``stability_kicked_bed`` maps the same response over schemes and Δt."""
    stabilised, problem = kicked_layer_response(SCHEMES["virtual mass C_v=1"], 0.01, steps=16)
    assert problem is None
    explicit, problem = kicked_layer_response(SCHEMES["paper (2 subloops)"], 0.01, steps=16)
    assert problem is None
    assert explicit[-4:].mean() > 0.05  # the data still probe the instability
    assert stabilised[-4:].mean() < 0.05
    assert stabilised[-4:].mean() < 0.3 * explicit[-4:].mean()


def test_subloop_projection_leaves_a_divergence_free_field_and_updates_rhs_and_pressure() -> None:
    """``FluidModel.project_subloop``: u* becomes divergence-free, and the right-hand side loses
    the same α_kΔt Gφ as u* while p gains φ (so the next Crank–Nicolson solve starts from the
    updated pressure)."""
    from bedload.fluid import operators as ops
    from bedload.fluid.model import FluidModel
    from bedload.fluid.stepper import ALPHA
    from bedload.grid import Grid

    zero = (0.0, 0.0, 0.0)
    grid = Grid((8, 10, 6), 0.1, (True, False, True), ((zero, zero), (zero, (1.0, 0.0, 0.0)), (zero, zero)))
    fluid = FluidModel(grid, 0.05, 1.0, scheme="y", cfl=0.5)
    rng = np.random.default_rng(3)
    u_star = [rng.normal(size=grid.shape) for _ in range(3)]
    rhs = [rng.normal(size=grid.shape) for _ in range(3)]
    ops.fill_velocity_ghosts(grid, u_star)
    u_before, rhs_before = [a.copy() for a in u_star], [a.copy() for a in rhs]
    p_before = fluid.pressure.copy()
    dt, k = 0.01, 1
    fluid.project_subloop(u_star, rhs, k, dt)
    divergence = ops.divergence(grid, u_star)
    assert np.max(np.abs(divergence)) < 1e-11 * np.max(np.abs(ops.divergence(grid, u_before)))
    phi = fluid.pressure - p_before
    coef = ALPHA[k] * dt / grid.dx
    inner = (slice(1, -1),) * 3
    for c in range(3):
        step = [0, 0, 0]
        step[c] = 1
        below = tuple(slice(1 - s, phi.shape[a] - 1 - s) for a, s in enumerate(step))
        gradient = coef * (phi[inner] - phi[below])
        removed = (u_before[c] - u_star[c])[inner]
        np.testing.assert_allclose(removed, gradient, rtol=0, atol=1e-12 * np.max(np.abs(gradient)))
        np.testing.assert_allclose((rhs_before[c] - rhs[c])[inner], removed, rtol=0, atol=1e-15)
