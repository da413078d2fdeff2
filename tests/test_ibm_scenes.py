"""The bouncing-sphere scene: config, lubrication forms and the e_wet measurement."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bedload import build_simulation, load_config
from bedload.scenes import bouncing_sphere
from bedload.scenes.settling_sphere import SettlingRun

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("cutoff", [0.0, 1.0])
def test_bouncing_config_picks_the_lubrication_form(cutoff: float) -> None:
    config = load_config(ROOT / "configs" / "validation" / "ibm_bouncing_sphere.toml").replace(
        bounce={"cells_per_d": 4, "lubrication_cutoff": cutoff})
    lubrication = build_simulation(config).model.lubrication
    assert lubrication.cutoff == (None if cutoff == 0.0 else pytest.approx(0.25))


def test_e_wet_leaves_out_the_launch_transient(monkeypatch) -> None:
    """u_a is the largest approach speed after 1 d of travel, u_r the largest rebound speed."""
    height = np.array([3.0, 2.9, 2.5, 1.9, 1.2, 0.6, 0.5, 0.55, 0.6])
    speed = np.array([0.0, 0.95, 0.80, 0.82, 0.81, 0.70, 0.1, -0.3, -0.2])
    run = SettlingRun(np.arange(9.0), speed, height, 1.0, None)
    monkeypatch.setattr(bouncing_sphere, "settle", lambda model, t_end, dt_max: run)
    monkeypatch.setattr(bouncing_sphere, "bouncing_model", lambda *args: None)
    result = bouncing_sphere.bounce(27.0, 30.0)
    assert result.approach == pytest.approx(0.82)  # not the 0.95 of the launch
    assert result.e_wet == pytest.approx(0.3 / 0.82)
    assert result.stokes_impact == pytest.approx(27.0 * 0.82)
