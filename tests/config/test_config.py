"""Config loading: typed values, one-line errors, non-physical values, committed configs."""

from __future__ import annotations

import math
import re
import tomllib

import pytest
from conftest import BEDLOAD_MINIMAL, ROOT

from bedload.config import load_config, loads_config
from bedload.errors import ConfigError


def error_of(text: str) -> str:
    with pytest.raises(ConfigError) as info:
        loads_config(text, path="case.toml")
    message = str(info.value)
    assert "\n" not in message
    return message


def test_defaults_are_the_paper_reference_setup_but_the_coupling_scheme():
    cfg = loads_config(BEDLOAD_MINIMAL)
    assert cfg.kind == "bedload_couette"
    assert cfg.geometry.box == (4.0, 20.0, 4.0)
    assert cfg["grid"]["cells_per_d"] == 10
    assert cfg.particles.count == 170
    assert cfg.dem.restitution == 0.7
    assert cfg.dem.stiffness_ratio == 0.2857
    assert cfg.dem.friction == 0.25
    assert cfg.ibm.transition_width == 1.3
    # the one departure from the paper's defaults: its forcing subloop (2, no projection) is
    # unstable in the dense bed (docs/coupling.md "Stability"; bedload.coupling.BEDLOAD_SCHEME)
    assert (cfg.ibm.forcing_subloops, cfg.ibm.subloop_projection) == (3, True)
    assert cfg.dem.lubrication is False
    d = cfg.derived
    assert (d["density_ratio"], d["Re_p"], d["theta"]) == (2.5, 1.0, 0.67)
    assert d["top_wall_speed"] == 10.0  # Γ̇ L_y/2 (Sec. II C)
    assert (d["cells_x"], d["cells_y"], d["cells_z"]) == (40, 200, 40)
    assert d["dt_dem"] == pytest.approx(1e-3 * math.sqrt(1 / d["g"]) / 50)


def test_config_is_immutable_and_replace_revalidates():
    cfg = loads_config(BEDLOAD_MINIMAL)
    with pytest.raises(TypeError):
        cfg.grid["cells_per_d"] = 3
    with pytest.raises(AttributeError):
        cfg.kind = "other"
    coarse = cfg.replace(grid={"cells_per_d": 5})
    assert coarse.derived["cells"] == 20 * 100 * 20
    assert cfg.derived["cells"] == 40 * 200 * 40
    with pytest.raises(ConfigError, match="grid.cells_per_d"):
        cfg.replace(grid={"cells_per_d": 1})


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ("[physics]\nreynols = 1.0\n", "physics.reynols"),
        ("[physic]\nreynolds = 1.0\n", "[physic]"),
        ("[grid]\ncells_per_d = 'ten'\n", "grid.cells_per_d"),
        ("[grid]\ncells_per_d = 10.5\n", "grid.cells_per_d"),
        ("[geometry]\nbox = [4.0, 20.0]\n", "geometry.box"),
        ("[dem]\nlubrication = 1\n", "dem.lubrication"),
    ],
)
def test_unknown_keys_and_wrong_types_name_the_key(extra, needle):
    assert needle in error_of(BEDLOAD_MINIMAL + extra)


def test_typo_suggests_the_key():
    assert "did you mean 'reynolds'" in error_of(BEDLOAD_MINIMAL + "[physics]\nreynols = 1.0\n")


def test_missing_required_and_kind():
    assert "run.t_end" in error_of('[scene]\nkind = "bedload_couette"\n[run]\ncfl = 0.5\n')
    assert "kind" in error_of("[run]\nt_end = 1.0\n")
    assert "unknown scene kind" in error_of('[scene]\nkind = "nope"\n')
    assert "not valid TOML" in error_of("[scene\n")


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ("[physics]\ndensity_ratio = -2.0\n", "physics.density_ratio = -2.0"),
        ("[physics]\ndensity_ratio = 0.0\n", "physics.density_ratio = 0.0"),
        ("[physics]\ndensity_ratio = 1.0\n", "> 1"),
        ("[physics]\nreynolds = -1.0\n", "physics.reynolds"),
        ("[physics]\nshields = 0.0\n", "physics.shields"),
        ("[geometry]\nbox = [0.5, 20.0, 4.0]\n", "L_x = 0.5 d is not larger than the largest grain"),
        ("[geometry]\nbox = [4.05, 20.0, 4.0]\n", "not a whole number of cells"),
        ("[geometry]\nfluid_thickness = 25.0\n", "geometry.fluid_thickness"),
        ("[particles]\ncount = 400\n", "particles.count = 400"),
        ("[particles]\ndispersion = 0.7\n", "particles.dispersion"),
        ("[dem]\nrestitution = 1.5\n", "dem.restitution"),
        ("[grid]\ncells_per_d = 3\n[ibm]\ntransition_width = 2.0\n", "ibm.transition_width"),
        ("[run]\n", "not valid TOML"),  # a second [run] table
    ],
)
def test_non_physical_values_are_rejected(extra, needle):
    assert needle in error_of(BEDLOAD_MINIMAL + extra)


DIMENSIONAL = BEDLOAD_MINIMAL + """
[dimensional]
rho_f = 1000.0
eta_f = 1e-3
g = 9.81
d = 2e-4
rho_p = 2500.0
"""


def test_dimensional_input_gives_the_dimensionless_set():
    cfg = loads_config(DIMENSIONAL + "shear_rate = 40.0\n")
    d = cfg.derived
    assert d["density_ratio"] == pytest.approx(2.5)
    assert d["Re_p"] == pytest.approx(1000 * 40 * 4e-8 / 1e-3)
    assert d["theta"] == pytest.approx(1e-3 * 40 / (1500 * 9.81 * 2e-4))
    assert d["time_scale_s"] == pytest.approx(1 / 40)
    # the same shear given through the top-wall speed Γ̇ h_f d with h_f = L_y/2 = 10
    by_wall = loads_config(DIMENSIONAL + "top_wall_speed = 0.08\n").derived
    assert by_wall["Re_p"] == pytest.approx(d["Re_p"])
    assert by_wall["theta"] == pytest.approx(d["theta"])


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        (DIMENSIONAL, "exactly one of them"),
        (DIMENSIONAL + "shear_rate = 1.0\ntop_wall_speed = 1.0\n", "exactly one of them"),
        (DIMENSIONAL.replace("eta_f = 1e-3", "eta_f = -1e-3") + "shear_rate = 1.0\n",
         "dimensional.eta_f = -0.001"),
        (DIMENSIONAL.replace("rho_p = 2500.0", "rho_p = 900.0") + "shear_rate = 1.0\n",
         "dimensional.rho_p = 900"),
        (DIMENSIONAL.replace("g = 9.81\n", "") + "shear_rate = 1.0\n", "dimensional.g is missing"),
        (DIMENSIONAL + "shear_rate = 1.0\n[physics]\nreynolds = 1.0\n", "not both"),
    ],
)
def test_dimensional_input_errors(text, needle):
    assert needle in error_of(text)


def committed_configs():
    return sorted((ROOT / "configs").rglob("*.toml"))


@pytest.mark.parametrize("path", committed_configs(), ids=lambda p: str(p.relative_to(ROOT)))
def test_committed_configs_load_and_open_with_a_comment(path):
    text = path.read_text()
    header = text.split("\n[", 1)[0]
    # what the scene is, the command that runs it and its cost
    assert header.startswith("# ")
    assert "bedload " in header
    assert "cost" in header.lower()
    load_config(path)


def test_table_one_has_the_sixteen_cases():
    # Table I: θ in {0.22, 0.33, 0.4, 0.5, 0.67} for Re_p in {0.1, 1, 10}, plus θ = 0.11 at Re_p = 10
    expected = {(re, th) for re in (0.1, 1.0, 10.0) for th in (0.22, 0.33, 0.4, 0.5, 0.67)}
    expected.add((10.0, 0.11))
    found = set()
    for path in (ROOT / "configs" / "table1").glob("*.toml"):
        match = re.fullmatch(r"rep([\d.]+)_theta([\d.]+)\.toml", path.name)
        assert match, path.name
        d = load_config(path).derived
        assert (d["Re_p"], d["theta"]) == (float(match[1]), float(match[2]))
        assert d["density_ratio"] == 2.5
        found.add((d["Re_p"], d["theta"]))
    assert found == expected


def test_reference_config_is_table_one_case():
    ref = tomllib.loads((ROOT / "configs" / "rep1_theta067.toml").read_text())
    table = tomllib.loads((ROOT / "configs" / "table1" / "rep1_theta0.67.toml").read_text())
    ref["run"].pop("output"), table["run"].pop("output")
    ref["scene"].pop("description"), table["scene"].pop("description")
    assert ref == table


def test_committed_config_reference_is_up_to_date():
    from bedload.config_doc import config_doc

    committed = (ROOT / "docs" / "config.md").read_text()
    assert committed == config_doc(), "docs/config.md is stale: run python scripts/gen_config_doc.py"


def test_run_file_scales_and_geometry_of_the_reference_case():
    from bedload.scenes.bedload_couette import run_geometry, run_scales

    cfg = load_config(ROOT / "configs" / "rep1_theta067.toml")
    scales = run_scales(cfg)
    assert scales["eta_f"] == 1.0 and scales["density_ratio"] == 2.5
    assert scales["g"][1] == pytest.approx(-1 / (1.5 * 0.67)) and scales["g"][0] == 0.0
    geometry = run_geometry(cfg)
    assert geometry["wall_velocity_top"] == (10.0, 0.0, 0.0)
    assert geometry["periodic"] == (True, False, True)
    assert geometry["ny"] == 200 and geometry["dx"] == 0.1
