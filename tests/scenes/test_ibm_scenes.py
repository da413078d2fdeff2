"""The bouncing-sphere scene: config, lubrication forms and the e_wet measurement."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from bedload import build_simulation, load_config
from bedload.scenes import bouncing_sphere
from bedload.scenes.settling_sphere import SettlingRun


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


SMALL = {
    "periodic_array": {"array": {"cells_per_d": 5}, "run": {"t_end": 0.05}},
    "rotating_sphere": {"sphere": {"box": 2.0, "cells_per_d": 4}, "run": {"t_end": 0.05}},
    "shear_sphere": {"shear": {"box": [2.0, 2.5, 2.0], "cells_per_d": 4}, "run": {"t_end": 0.05}},
    "settling_sphere": {"settling": {"case": "custom", "density_ratio": 2.0, "box": [3.0, 4.0, 3.0],
                                     "start_height": 2.0, "cells_per_d": 4},
                        "run": {"t_end": 0.1}},
    "bouncing_sphere": {"bounce": {"box": [3.0, 4.0, 3.0], "start_gap": 1.5, "cells_per_d": 4},
                        "run": {"t_end": 0.1}},
}
SERIES = {"periodic_array": ["force", "superficial_velocity", "K"],
          "rotating_sphere": ["torque", "torque_ratio"],
          "shear_sphere": ["omega_ratio", "stresslet_ratio"],
          "settling_sphere": ["velocity", "height"], "bouncing_sphere": ["velocity", "height"]}
SUMMARY = {"periodic_array": "K = ", "rotating_sphere": "torque/(8 pi eta a^3 omega) = ",
           "shear_sphere": "omega/(shear/2) = ", "settling_sphere": "u_max/u_inf = ",
           "bouncing_sphere": "e_wet = "}


def small_config(kind: str, tmp_path: Path, **run) -> Path:
    """The shipped config of ``kind`` made small (``SMALL``), writing into ``tmp_path``."""
    import tomllib

    name = kind if kind == "periodic_array" else kind.removesuffix("_sphere")
    doc = tomllib.loads((ROOT / "configs" / "validation" / f"ibm_{name}"
                         f"{'_sphere' if kind.endswith('_sphere') else ''}.toml").read_text())
    for section, values in SMALL[kind].items():
        doc[section].update(values)
    doc["run"].update(output=str(tmp_path / f"{kind}.h5"), **run)
    path = tmp_path / f"{kind}.toml"
    path.write_text("".join(f"[{section}]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in table.items())
                            for section, table in doc.items()))
    return path


def _toml(value) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, list):
        return "[" + ", ".join(map(_toml, value)) + "]"
    return repr(value)


@pytest.mark.parametrize("kind", sorted(SMALL))
def test_every_ibm_scene_writes_its_series_and_a_summary(kind, tmp_path, capsys) -> None:
    from bedload.cli import main
    from bedload.io.runfile import open_run

    path = small_config(kind, tmp_path)
    assert main(["run", str(path)]) == 0
    err = capsys.readouterr().err
    summaries = [line for line in err.splitlines() if f"{kind}: {SUMMARY[kind]}" in line]
    assert len(summaries) == 1, err
    with open_run(tmp_path / f"{kind}.h5") as run:
        series = run.series
        assert run.attrs["scene_kind"] == kind and run.snapshot_count == 1
        assert run.snapshot_times[-1] == pytest.approx(series["t"][-1])
    assert set(SERIES[kind]) <= set(series)
    t_end = load_config(path)["run"]["t_end"]
    assert len(series["t"]) >= 3 and series["t"][-1] >= t_end * (1 - 1e-9)
    for name in SERIES[kind]:
        assert np.all(np.isfinite(series[name][1:])), name


def _validation_run(kind: str):
    """(steps, value) of the validation run of the small form of ``kind``."""
    from bedload.coupling import CouplingParameters
    from bedload.scenes.periodic_array import drag_coefficient
    from bedload.scenes.rotating_sphere import rotating_torque

    if kind == "periodic_array":
        result = drag_coefficient(0.064, 5, CouplingParameters())
        return result.converged, result.steps, result.K
    ratio, result = rotating_torque(2.0, 4, CouplingParameters())
    return result.converged, result.steps, ratio


# the validation's 1e-4 per check as a rate: checks 2 steps of 0.005 L²/ν apart (array,
# d/Δx = 5), every step of 0.03125/ω (rotating sphere, d/Δx = 4)
@pytest.mark.parametrize(("kind", "name", "tolerance"), [("periodic_array", "K", 1e-4 / 0.01),
                                                         ("rotating_sphere", "torque_ratio",
                                                          1e-4 / 0.03125)])
def test_steady_stop_is_the_validation_test(kind, name, tolerance, tmp_path) -> None:
    """The scene's steady stop is the validation's test: the same value at the same step, well
    before t_end."""
    from bedload.io.runfile import open_run

    config = load_config(small_config(kind, tmp_path, t_end=2.0, steady_tolerance=tolerance))
    simulation = build_simulation(config)
    simulation.show_progress = False
    simulation.run()
    converged, steps, value = _validation_run(kind)
    assert converged and simulation.model.iteration == steps
    with open_run(tmp_path / f"{kind}.h5") as run:
        assert run.series[name][-1] == pytest.approx(value, rel=1e-9)
    assert simulation.model.time < 1.0


def test_steady_value_does_not_depend_on_a_t_end_between_steps(tmp_path) -> None:
    """t_end = 10.5 steps ends on step 11 with every step full: the same state as t_end = 11
    steps (a shortened last step would change K by several per cent)."""
    from bedload.io.runfile import open_run

    ends = {}
    for steps in (10.5, 11.0):
        out = tmp_path / f"{steps}"
        out.mkdir()
        config = load_config(small_config("periodic_array", out, t_end=steps * 0.005))
        simulation = build_simulation(config)
        simulation.show_progress = False
        simulation.run()
        with open_run(out / "periodic_array.h5") as run:
            ends[steps] = run.series
    assert len(ends[10.5]["t"]) == 12  # t = 0 and 11 steps
    np.testing.assert_allclose(ends[10.5]["dt"][1:], 0.005, rtol=1e-12)
    assert ends[10.5]["K"][-1] == pytest.approx(ends[11.0]["K"][-1], rel=1e-12)


def test_every_ibm_key_of_every_scene_reaches_the_coupling() -> None:
    """Each scene kind's ``[ibm]`` keys set the ``CouplingParameters`` field of their name
    (``transition_width``: ``thickness``): a key the builder dropped would leave the run on
    its default scheme without a word."""
    import dataclasses

    from bedload.coupling import CouplingParameters
    from bedload.scenes import all_kinds
    from bedload.scenes._common import SECTION_FIELDS, coupling_parameters

    defaults = CouplingParameters()
    checked = 0
    for kind in all_kinds().values():
        for section in kind.sections:
            if section.name != "ibm":
                continue
            for key in section.keys:
                field = SECTION_FIELDS.get(key.name, key.name)
                assert field in {f.name for f in dataclasses.fields(CouplingParameters)}, key.name
                value = {bool: not getattr(defaults, field), float: 0.123, int: 7,
                         str: key.choices[-1] if key.choices else "x"}[key.type]
                assert getattr(coupling_parameters({key.name: value}), field) == value
                checked += 1
    assert checked > 20
