"""The virtual-mass stabilisation of the coupling (docs/coupling.md "Stability").

Unit checks of the DEM's integration mass (contacts keep t_col and restitution, gravity acts
on the true mass) and the regression test of issue 5: the top layer of the demo bed, kicked
vertically, must stop ringing (with the paper's explicit scheme, ``virtual_mass = 0``, it
keeps ringing at the edge of stability).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bedload.coupling import VIRTUAL_MASS_COEFFICIENT, CouplingParameters
from bedload.dem.contacts import ContactLaw
from bedload.dem.particles import Particles
from bedload.dem.system import DemSystem
from bedload.dem.walls import FlatWall
from bedload.errors import ConfigError

DATA = Path(__file__).resolve().parent / "data"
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


def test_virtual_mass_parameter_and_scene_defaults() -> None:
    from bedload.scenes import bedload_couette
    from bedload.scenes._ibm_common import IBM_SECTION

    assert CouplingParameters().virtual_mass == VIRTUAL_MASS_COEFFICIENT
    for section in (bedload_couette.IBM, IBM_SECTION):
        assert section.key("virtual_mass").default == VIRTUAL_MASS_COEFFICIENT
    with pytest.raises(ConfigError):
        CouplingParameters(virtual_mass=-0.5)


def kicked_layer_response(tmp_path: Path, virtual_mass: float,
                          steps: int = 16, kick: float = 1e-2) -> np.ndarray:
    """Alternating part |d_{n+1} − 2 d_n + d_{n−1}|/4 of the top bed layer's mean vertical
    velocity response d_n (kicked minus unkicked run, per kick) after an in-phase vertical kick,
    from the demo bed at t = 54.5 (``data/demo_bed_t54.5.chk.h5``, see data/README.md)."""
    from bedload import build_simulation, load_config

    root = Path(__file__).resolve().parents[1]
    config = load_config(root / "configs" / "demo.toml").replace(
        run={"output": str(tmp_path / "unused.h5"), "checkpoint_interval": 0.0},
        ibm={"virtual_mass": virtual_mass})
    sim = build_simulation(config)  # not prepared: the checkpoint replaces the initialisation
    mean_velocity = []
    for size in (0.0, kick):
        sim.restore(DATA / "demo_bed_t54.5.chk.h5")
        p = sim.model.dem.particles
        layer = (p.kind == 1) & (p.position[:, 1] > 4.0) & (p.position[:, 1] < 5.4)
        p.velocity[layer, 1] += size
        history = []
        for _ in range(steps):
            sim.model.time_step(0.01)
            assert sim.model.health() is None
            history.append(p.velocity[layer, 1].mean())
        mean_velocity.append(np.array(history))
    d = (mean_velocity[1] - mean_velocity[0]) / kick
    return np.abs(d[2:] - 2.0 * d[1:-1] + d[:-2]) / 4.0


def test_kicked_top_layer_oscillation_decays(tmp_path: Path) -> None:
    """Issue 5's mode: the top layer kicked vertically rings with period 2Δt. The paper's
    explicit scheme (virtual_mass = 0, the default) keeps it at ≈ 10 % of the kick for the whole
    16 steps (measured decay 0.995 per step: the edge of stability where other states of the
    same run blew up); the stabilisation with C_v = 1 damps it below 5 % (measured 1.4 %,
    docs/coupling.md)."""
    stabilised = kicked_layer_response(tmp_path, 1.0)
    explicit = kicked_layer_response(tmp_path, 0.0)
    assert explicit[-4:].mean() > 0.05  # the data still probe the instability
    assert stabilised[-4:].mean() < 0.05
    assert stabilised[-4:].mean() < 0.3 * explicit[-4:].mean()
