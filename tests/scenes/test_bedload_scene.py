"""The coupled ``bedload_couette`` scene end to end on a tiny box: a run interrupted after a
checkpoint and resumed with ``bedload run --resume`` writes the same run file, bit for bit, as
the uninterrupted run, and the resumed run does not repeat the initialisation."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from conftest import ROOT, interrupted_run, run_file_datasets, tiny_config, tiny_text

import bedload.scenes.bedload_couette
from bedload import build_simulation, load_config
from bedload.cli import main


def test_resumed_run_equals_the_uninterrupted_one_and_skips_the_initialisation(tmp_path, monkeypatch,
                                                                                capsys):
    assert main(["run", str(tiny_config(tmp_path, "whole"))]) == 0
    # not a terminal: each phase reports as log lines, the run ends with its closing line
    log = capsys.readouterr().err
    assert "dry settling:" in log and "fixed-bed Couette phase:" in log
    assert "run: t = 0.6/0.6, step " in log and "s per 1/Γ̇, ETA 0 s" in log
    assert main(["info", str(tmp_path / "whole.h5")]) == 0
    assert "progress: t = 0.6 of t_end = 0.6 (100.0 %), finished" in capsys.readouterr().out

    checkpoint = interrupted_run(tiny_config(tmp_path, "cut"))

    def no_second_initialisation(*args) -> None:
        raise AssertionError("a resumed run repeated the initialisation")

    monkeypatch.setattr(bedload.scenes.bedload_couette, "initialise_bedload", no_second_initialisation)
    assert main(["run", str(tiny_config(tmp_path, "cut")), "--resume", str(checkpoint)]) == 0

    whole, cut = run_file_datasets(tmp_path / "whole.h5"), run_file_datasets(tmp_path / "cut.h5")
    assert sorted(whole) == sorted(cut)
    assert len(whole["snapshots/t"]) == 7
    for key in whole:
        np.testing.assert_array_equal(cut[key], whole[key], err_msg=key)


def test_field_output_matches_the_plane_means_and_opens_as_xdmf(tmp_path):
    """The 3-D fields (x fastest) averaged over x–z planes by hand give the run file's
    ``planes/eps``, ``eps_u`` and ``eps_p``, computed by another path (``bedload.ibm.planes``);
    the XDMF file names every field output and dataset shape."""
    import xml.etree.ElementTree as ET

    path = tmp_path / "fields.toml"
    path.write_text(tiny_text(tmp_path / "fields.h5", run={"snapshot_interval": 0.3, "fields_interval": 0.3}))
    assert main(["run", str(path)]) == 0
    with h5py.File(tmp_path / "fields.h5", "r") as f:
        times = f["fields/t"][()]
        np.testing.assert_array_equal(times, f["snapshots/t"][()])
        assert len(times) == 3  # 0, 0.3, 0.6
        velocity, pressure, alpha = f["fields/velocity"][()], f["fields/pressure"][()], f["fields/alpha"][()]
        nz, ny, nx = alpha.shape[1:]
        assert (nx, ny, nz) == (12, 16, 12)
        fluid = 1.0 - alpha
        for k in range(len(times)):
            np.testing.assert_allclose(fluid[k].mean(axis=(0, 2)), f["planes/eps"][k], rtol=0, atol=1e-14)
            eps_u = (fluid[k][..., None] * velocity[k]).mean(axis=(0, 2))
            np.testing.assert_allclose(eps_u, f["planes/eps_u"][k], rtol=0, atol=1e-13)
            np.testing.assert_allclose((fluid[k] * pressure[k]).mean(axis=(0, 2)), f["planes/eps_p"][k],
                                       rtol=1e-12, atol=1e-12)
        assert float(np.abs(velocity[-1][..., 0]).max()) > 0.5  # the sheared flow is in it
    root = ET.parse(tmp_path / "fields.xdmf").getroot()
    grids = root.findall("./Domain/Grid/Grid")
    assert [float(g.find("Time").get("Value")) for g in grids] == pytest.approx(list(times))
    assert grids[0].find("Topology").get("Dimensions") == f"{nz + 1} {ny + 1} {nx + 1}"
    names = {a.get("Name"): a for a in grids[-1].findall("Attribute")}
    assert sorted(names) == ["alpha", "pressure", "velocity"]
    source = names["velocity"].findall("DataItem/DataItem")[1]
    assert source.text == "fields.h5:/fields/velocity"
    assert source.get("Dimensions") == f"3 {nz} {ny} {nx} 3"


def test_fields_interval_is_refused_where_a_scene_has_no_fields(tmp_path, capsys):
    path = tmp_path / "dem.toml"
    text = (ROOT / "configs" / "dem_bed.toml").read_text()
    text = text.replace('output = "runs/dem_bed.h5"', f'output = "{tmp_path / "dem.h5"}"\nfields_interval = 1.0')
    path.write_text(text)
    assert main(["run", str(path)]) == 2
    assert "no 3-D fields" in capsys.readouterr().err
    assert not (tmp_path / "dem.h5").exists()


def test_kept_checkpoint_starts_a_finer_run_with_the_same_grains(tmp_path, capsys):
    """``[run] keep_checkpoints`` keeps the state at t = 0.3; ``--start-from`` carries it to
    d/Δx = 6: the grains are the checkpoint's, the clock goes on from its time, the fluid is
    the coarse one interpolated (the lid's velocity exact on the finer wall faces), and no
    initialisation runs."""
    from bedload.io.checkpoint import load_checkpoint
    from bedload.io.runfile import open_run

    coarse = tmp_path / "coarse.toml"
    coarse.write_text(tiny_text(tmp_path / "coarse.h5", run={"keep_checkpoints": [0.3]}))
    assert main(["run", str(coarse)]) == 0
    kept = tmp_path / "coarse.t0.3.chk.h5"
    state = load_checkpoint(kept)
    t_kept = float(state["simulation"]["time"])
    assert 0.3 <= t_kept < 0.4
    capsys.readouterr()
    fine = tmp_path / "fine.toml"
    fine.write_text(tiny_text(tmp_path / "fine.h5", grid={"cells_per_d": 6}, run={"t_end": 0.5}))
    assert main(["run", str(fine), "--start-from", str(kept)]) == 0
    assert "dry settling" not in capsys.readouterr().err
    with open_run(tmp_path / "fine.h5") as run:
        times = run.snapshot_times
        first = run.snapshot(0)
        assert run.geometry["dx"] == pytest.approx(1 / 6)
    assert times[0] == pytest.approx(t_kept) and times[-1] == pytest.approx(0.5)
    np.testing.assert_array_equal(first["particles/position"],
                                  state["model"]["dem"]["particles"]["position"])


def test_start_from_a_checkpoint_of_another_box_is_one_line(tmp_path, capsys):
    coarse = tmp_path / "coarse.toml"
    coarse.write_text(tiny_text(tmp_path / "coarse.h5", run={"t_end": 0.1}))
    assert main(["run", str(coarse)]) == 0
    other = tmp_path / "other.toml"
    other.write_text(tiny_text(tmp_path / "other.h5", geometry={"box": [3.0, 5.0, 3.0]}))
    capsys.readouterr()
    assert main(["run", str(other), "--start-from", str(tmp_path / "coarse.chk.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "box" in err[0]


def test_wall_limit_stops_with_a_checkpoint_and_the_resume_finishes_the_same_run(tmp_path,
                                                                                 capsys):
    """`--wall-limit 1s` (below the 30 s margin): the run stops after its first step with a
    checkpoint and a closed run file (plain h5py opens it); the resumed run ends as the
    uninterrupted one, bit for bit."""
    import h5py

    assert main(["run", str(tiny_config(tmp_path, "whole"))]) == 0
    cut = tiny_config(tmp_path, "cut")
    assert main(["run", str(cut), "--wall-limit", "1s"]) == 0
    log = capsys.readouterr().err
    assert "wall limit: stopped at t = " in log and "resume with --resume" in log
    with h5py.File(tmp_path / "cut.h5", "r") as f:  # closed cleanly, no final snapshot
        assert len(f["snapshots/t"]) < 7
    assert main(["run", str(cut), "--resume", str(tmp_path / "cut.chk.h5")]) == 0
    whole, resumed = run_file_datasets(tmp_path / "whole.h5"), run_file_datasets(tmp_path / "cut.h5")
    for key in ("particles/position", "particles/velocity", "snapshots/t"):
        np.testing.assert_array_equal(resumed[key], whole[key], err_msg=key)


def test_inclined_bed_tilts_gravity_into_a_fluid_body_force_and_the_grains_reduced_weight(tmp_path):
    """[geometry] slope_deg = α: the fluid is driven by g sin α along x, the grains carry the
    reduced gravity (1 − 1/r) g (sin α, −cos α, 0), and only −g cos α ŷ is hydrostatic."""
    import math

    path = tiny_config(tmp_path, "slope", geometry={"slope_deg": 10.0})
    config = load_config(path)
    model, derived = build_simulation(config).model, config.derived
    g, r, a = derived["g"], derived["density_ratio"], math.radians(10.0)
    np.testing.assert_allclose(model.fluid.body_force, (g * math.sin(a), 0.0, 0.0), rtol=1e-14)
    np.testing.assert_allclose(model.dem.gravity, (1 - 1 / r) * g * np.array([math.sin(a), -math.cos(a), 0.0]),
                               rtol=1e-14)
    np.testing.assert_allclose(model.gravity, (0.0, -g * math.cos(a), 0.0), rtol=1e-14)
    assert main(["info", str(path)]) == 0  # rung 0 says it has no solution for a slope, no traceback


def test_factored_viscous_scheme_doubles_the_reference_box_time_step():
    from bedload.scenes.bedload_couette import scene_time_step

    config = load_config(ROOT / "configs" / "rep1_theta067.toml")  # Re_p = 1: ν = 1 (d, 1/Γ̇)
    dx, lid = 0.1, 10.0
    # auto: Crank–Nicolson along y only, x and z explicit: ν Δt (2 directions)/Δx² <= 0.5
    assert scene_time_step(config) == (pytest.approx(0.5 * dx**2 / 2.0), "y")
    # all three implicit: the lid's advective CFL 0.5 binds
    factored = config.replace(fluid={"viscous": "factored"})
    assert scene_time_step(factored) == (pytest.approx(0.5 * dx / lid), "factored")
    assert build_simulation(factored.replace(run={"output": "unused.h5"})).model.fluid.scheme == "factored"
    # Re_p = 0.1 (ν = 10): y would be held to ν Δt/Δx² = 0.25, the transform solve takes the
    # lid's limit; Re_p = 10: no viscous solve
    slow = load_config(ROOT / "configs" / "table1" / "rep0.1_theta0.67.toml")
    assert scene_time_step(slow) == (pytest.approx(0.5 * dx / lid), "all")
    fast = load_config(ROOT / "configs" / "table1" / "rep10_theta0.67.toml")
    assert scene_time_step(fast) == (pytest.approx(0.5 * dx / lid), "explicit")


def test_factored_scheme_runs_the_tiny_bed_and_a_resume_keeps_the_scheme(tmp_path, capsys):
    config = tiny_config(tmp_path, "factored", fluid={"viscous": "factored"})
    assert main(["run", str(config)]) == 0
    capsys.readouterr()
    written = run_file_datasets(tmp_path / "factored.h5")
    assert len(written["snapshots/t"]) == 7
    assert all(np.all(np.isfinite(v)) for v in written.values() if v.dtype.kind == "f")
    checkpoint = interrupted_run(tiny_config(tmp_path, "cut"))  # auto: another scheme
    config.write_text(config.read_text().replace("factored.h5", "cut.h5"))
    assert main(["run", str(config), "--resume", str(checkpoint)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fluid.viscous" in err[0]


def test_a_stretched_y_grid_keeps_the_bed_uniform_and_runs_to_a_profile(tmp_path):
    """y_growth > 1: Δy = Δx up to the nominal bed top plus y_uniform_above_bed, taller cells
    above; the tiny bed runs, its run file carries the planes' faces and upscales."""
    from bedload.upscaling.pipeline import upscale

    stretched = {"y_growth": 1.2, "y_uniform_above_bed": 1.0}
    config = load_config(tiny_config(tmp_path, "stretched", grid=stretched))
    derived = config.derived
    assert derived["uniform_top"] == pytest.approx(3.0)  # nominal bed top 4 − 2, plus 1
    assert derived["cells_y"] < 16  # 4 d at d/Δx = 4 would be 16 uniform cells
    sim = build_simulation(config)
    grid = sim.model.fluid.grid
    heights = grid.y_cell_heights
    assert np.all(heights[:12] == pytest.approx(0.25)) and heights[12] > 0.25
    assert grid.box[1] == pytest.approx(4.0) and grid.cells[1] == derived["cells_y"]
    sim.run()
    with h5py.File(tmp_path / "stretched.h5") as f:
        np.testing.assert_allclose(f["planes/y_faces"][()], grid.y_face_heights, rtol=0,
                                   atol=1e-15)
    profiles = upscale(tmp_path / "stretched.h5", hg=0.5, window=(0.1, 0.6))
    uniform_config = load_config(tiny_config(tmp_path, "uniform"))
    build_simulation(uniform_config).run()
    uniform = upscale(tmp_path / "uniform.h5", hg=0.5, window=(0.1, 0.6))
    # the clear fluid between the uniform part and the lid: the same Couette flow
    above = (profiles["y"] > 3.0) & (profiles["y"] < 3.8)
    lid = derived["top_wall_speed"]
    assert np.array_equal(profiles["y"].values, uniform["y"].values)
    u_stretched, u_uniform = profiles["u_f"].values[above.values], uniform["u_f"].values[above.values]
    assert np.max(np.abs(u_stretched - u_uniform)) <= 0.02 * lid


def test_a_grain_whose_forcing_reaches_the_stretched_cells_stops_the_run(tmp_path):
    config = load_config(tiny_config(tmp_path, "lifted", grid={"y_growth": 1.2,
                                                              "y_uniform_above_bed": 1.0}))
    sim = build_simulation(config)
    sim.prepare()  # the settled bed, its top below 3 d
    model = sim.model
    assert model.health() is None
    model.dem.particles.position[-1, 1] = 2.9
    problem = model.health()
    assert problem is not None and "above the uniform part of the grid" in problem


def test_the_dem_section_chooses_the_lubrication_form(tmp_path):
    """[dem] lubrication switches eq. (D1) on; lubrication_cutoff > 0 (in Δx) makes it the
    resolved-gap correction below δ_c = cutoff Δx, 0 the paper's form to R/2."""
    paper = build_simulation(load_config(tiny_config(tmp_path, "d1", dem={"lubrication": True}))).model
    assert paper.lubrication is not None and paper.lubrication.cutoff is None
    path = tiny_config(tmp_path, "gap", dem={"lubrication": True, "lubrication_cutoff": 1.0})
    model = build_simulation(load_config(path)).model
    assert model.params.lubrication_cutoff == 1.0
    assert model.lubrication.cutoff == pytest.approx(model.fluid.grid.dx)
    assert build_simulation(load_config(tiny_config(tmp_path, "off"))).model.lubrication is None
