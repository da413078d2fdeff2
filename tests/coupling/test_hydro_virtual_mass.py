"""The hydrodynamic virtual mass (``HydroVirtualMass``, docs/coupling.md "Stability"): the
relaxation of the held load, its restart, its parameter, and the dense-bed mode it damps."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import restarted_state_matches

from bedload.coupling import HYDRO_SCHEME, CouplingParameters, HydroVirtualMass
from bedload.dem.contacts import ContactLaw
from bedload.dem.particles import FIXED, Particles
from bedload.dem.system import DemSystem
from bedload.errors import ConfigError
from bedload.grid import Grid
from bedload.ibm.loads import HydroLoads
from bedload.scenes._ibm_common import coupled_model
from bedload.validation.cases.stability_bed import SCHEMES, kicked_layer_response

LAW = ContactLaw(restitution=0.7, t_col=1e-2, kt_ratio=0.2857, friction=0.25)


def two_grains(density_ratio: float = 2.5) -> DemSystem:
    p = Particles(np.array([1.0, 1.0]), np.array([[0.0, 2.0, 0.0], [3.0, 2.0, 0.0]]), density_ratio)
    return DemSystem(p, LAW, gravity=(0.0, 0.0, 0.0))


def loads(force: np.ndarray) -> HydroLoads:
    return HydroLoads(np.array(force, float), 2.0 * np.array(force, float), np.ones((2, 3, 3)))


def test_the_held_load_follows_the_recursion_of_schwarz_on_the_load_alone() -> None:
    """(m_p + m_h) F̃^k = m_p F^k + m_h F̃^{k−1} with m_h = C_h ρ_f V_p: for r = 2.5, C_h = 10
    the weight of the old load is β = 10/12.5 = 0.8, computed here from the masses directly."""
    dem = two_grains()
    p = dem.particles
    relaxed = HydroVirtualMass(dem, 10.0)
    m_h = 10.0 * p.volume()
    beta = m_h / (p.mass + m_h)
    assert beta == pytest.approx(np.full(2, 0.8))
    first = relaxed.relax(loads([[1.0, 0, 0], [0, 2.0, 0]]))  # starts as if steady
    np.testing.assert_array_equal(first.force, [[1.0, 0, 0], [0, 2.0, 0]])
    second = relaxed.relax(loads([[3.0, 0, 0], [0, -2.0, 0]]))
    expected = beta[:, None] * first.force + (1 - beta[:, None]) * np.array([[3.0, 0, 0], [0, -2.0, 0]])
    np.testing.assert_allclose(second.force, expected, rtol=1e-15)
    np.testing.assert_allclose(second.torque, 2.0 * expected, rtol=1e-15)
    np.testing.assert_array_equal(second.stresslet, np.ones((2, 3, 3)))  # not held by the DEM


def test_a_steady_load_is_unchanged_and_a_fixed_grain_keeps_its_own() -> None:
    dem = two_grains()
    dem.particles.kind[1] = FIXED
    relaxed = HydroVirtualMass(dem, 10.0)
    steady = [[0.5, -1.0, 0.25], [2.0, 0.0, 0.0]]
    for _ in range(5):
        held = relaxed.relax(loads(steady))
    np.testing.assert_allclose(held.force, steady, rtol=1e-15)
    held = relaxed.relax(loads([[0.5, -1.0, 0.25], [7.0, 0.0, 0.0]]))
    assert held.force[1, 0] == 7.0  # fixed: the substep's own load
    np.testing.assert_allclose(held.force[0], steady[0], rtol=1e-15)


def test_off_returns_the_substep_load_itself() -> None:
    relaxed = HydroVirtualMass(two_grains(), 0.0)
    given = loads([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    assert relaxed.relax(given) is given
    assert not relaxed.enabled


def test_parameter_is_checked_and_off_by_default() -> None:
    from bedload.scenes import bedload_couette
    from bedload.scenes._ibm_common import IBM_SECTION

    assert CouplingParameters().hydro_virtual_mass == 0.0
    for section in (bedload_couette.IBM, IBM_SECTION):
        assert section.key("hydro_virtual_mass").default == 0.0
    for bad in (-1.0, float("inf"), float("nan")):
        with pytest.raises(ConfigError):
            CouplingParameters(hydro_virtual_mass=bad)


def settling_pair():
    grid = Grid((12, 16, 12), 1.0 / 4, (True, False, True))
    positions = np.array([[1.5, 2.6, 1.5], [1.45, 1.3, 1.6]])
    return coupled_model(grid, 0.5, HYDRO_SCHEME, [1.0, 0.9], positions, ["free", "free"],
                         density_ratio=2.0, gravity=(0.0, -1.0, 0.0), walls_y=True)


def test_restart_with_the_hydrodynamic_virtual_mass_is_bit_for_bit(tmp_path) -> None:
    straight, saved = restarted_state_matches(settling_pair, tmp_path / "c.h5")
    assert "hydro_virtual_mass" in saved
    assert straight.dem.particles.velocity[0, 1] < 0.0


def test_it_damps_the_dense_bed_mode_of_the_full_increment() -> None:
    """The demo bed's kicked top layer with the full increment and the enclosed fluid rings up
    (``stability_kicked_bed``: decay 4.0 at Δt = 0.005); with C_h = 10 it decays (0.04)."""
    relaxed, problem = kicked_layer_response(
        SCHEMES["converged, full increment, enclosed fluid, hydrodynamic virtual mass"], 0.005)
    assert problem is None
    plain, problem = kicked_layer_response(SCHEMES["converged, full increment, enclosed fluid"], 0.005)
    assert problem is None
    assert plain[-4:].mean() > plain[:4].mean()  # the data still probe the instability
    assert relaxed[-4:].mean() < 0.5 * relaxed[:4].mean()


def test_the_config_block_of_docs_ibm_builds_capped_hydro_scheme(tmp_path) -> None:
    """docs/ibm.md "Using it" gives the [ibm] block of CAPPED_HYDRO_SCHEME; the bedload scene
    built with it carries that scheme's forcing parameters."""
    import tomllib

    from conftest import ROOT

    from bedload import build_simulation, load_config
    from bedload.coupling import CAPPED_HYDRO_SCHEME

    text = (ROOT / "docs" / "ibm.md").read_text()
    block = text[text.index("```toml\n[ibm]") + len("```toml\n"):]
    ibm = tomllib.loads(block[:block.index("```")])["ibm"]
    config = load_config(ROOT / "configs" / "demo.toml").replace(
        run={"output": str(tmp_path / "run.h5"), "checkpoint_interval": 0.0}, ibm=ibm)
    params = build_simulation(config).model.params
    for name in ibm:
        assert getattr(params, name) == getattr(CAPPED_HYDRO_SCHEME, name), name
