"""The periodic settling scene (``periodic_settling``): fluid plus sphere gain no momentum (the
mean pressure gradient holds the mixture's weight), the scene runs from its config, and the
hindered-settling reference (Hasimoto's series with Sangani & Acrivos' terms) agrees with Zick &
Homsy's exact K where both exist."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bedload.cli import main
from bedload.coupling import CouplingParameters
from bedload.scenes.periodic_settling import settling_model, sphere_velocity
from bedload.validation.cases.hindered_settling import hasimoto_k
from bedload.validation.cases.ibm import zick_homsy_table


@pytest.mark.parametrize("phi", [0.027, 0.064])
def test_the_series_meets_zick_and_homsy(phi):
    assert hasimoto_k(phi) == pytest.approx(zick_homsy_table()[phi], rel=1e-3)


def test_fluid_and_sphere_gain_no_momentum():
    """From rest, 40 steps: the sphere settles, the fluid rises, and the total vertical momentum
    ρ_f ∫ (1 − α) v dv + m_p V_p stays zero."""
    model = settling_model(0.05, 5, 2.0, 0.01, CouplingParameters())
    n = model.fluid.grid.cells[0]
    dt = 0.5 / n**2
    for _ in range(40):
        model.time_step(dt)
    grid, p = model.fluid.grid, model.dem.particles
    inner = grid.interior_slices(1)
    fluid = float(np.sum((1.0 - model.ibm.alpha[1][inner]) * model.fluid.velocity[1][inner])) * grid.dx**3
    sphere = float(p.mass[0]) * sphere_velocity(model)
    assert sphere < 0.0 and fluid > 0.0
    # the body force on the whole grid balances the sphere's reduced weight exactly, and the
    # loads are the fluid's momentum budget: what is left is the solver's tolerances, 1e-4
    assert abs(fluid + sphere) < 1e-4 * abs(sphere)


def test_the_scene_runs_from_its_config(tmp_path, capsys):
    root = Path(__file__).resolve().parents[2]
    text = (root / "configs" / "validation" / "ibm_hindered_settling.toml").read_text()
    text = text.replace('output = "runs/ibm_hindered_settling.h5"', f'output = "{tmp_path / "s.h5"}"')
    text = text.replace("t_end = 2.0 ", "t_end = 0.01 ").replace("cells_per_d = 10", "cells_per_d = 5")
    config = tmp_path / "s.toml"
    config.write_text(text)
    assert main(["run", str(config)]) == 0
    assert (tmp_path / "s.h5").exists()
