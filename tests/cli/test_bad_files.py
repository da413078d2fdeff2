"""Bad files and existing outputs at the command line: one line, exit 2, nothing written lost.

Covers HDF5 files with garbage after the signature, outputs naming folders, folders given as
inputs, checkpoints of another scene, files `bedload info` cannot summarise, `--overwrite`, and
resumes whose config changes the physics (`--allow-config-change`). No simulation is advanced:
checkpoints are written from freshly built simulations.
"""

from __future__ import annotations

import json
import random
import tomllib
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from bedload import build_simulation, load_config
from bedload.cli import main
from bedload.io.checkpoint import save_checkpoint
from bedload.io.runfile import RunWriter, open_run
from bedload.rheology.profiles import write_profiles
from bedload.rheology.synthetic import SyntheticTruth, synthetic_profiles
from bedload.simulation import Simulation
from bedload.upscaling.synthetic import hydrostatic_bed

SIGNATURE = b"\x89HDF\r\n\x1a\n"


def one_line_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, (code, err)
    return lines[0]


@pytest.fixture(scope="module")
def run_file(tmp_path_factory) -> Path:
    return hydrostatic_bed(tmp_path_factory.mktemp("run") / "bed.h5",
                           times=np.arange(540.0, 601.0, 5.0), layers=4)


@pytest.fixture(scope="module")
def profiles_file(tmp_path_factory) -> Path:
    p = synthetic_profiles(SyntheticTruth(re_p=1.0, theta=0.67), seed=3)
    return write_profiles(tmp_path_factory.mktemp("profiles") / "case.h5", p.y, p.variables,
                          p.attrs)


def couette_config(folder: Path, name: str = "couette.toml", **fluid: float) -> Path:
    """The shipped fluid Couette config writing into ``folder``, with ``[fluid]`` changes."""
    text = (ROOT / "configs/validation/fluid_couette.toml").read_text()
    doc = tomllib.loads(text)
    lines = [line for line in text.splitlines() if not line.startswith("output")]
    text = "\n".join(lines).replace("[run]", f"[run]\noutput = {json.dumps(str(folder / 'c.h5'))}\n"
                                    "checkpoint_interval = 0.05", 1)
    for key, value in fluid.items():
        text = text.replace(f"{key} = {doc['fluid'][key]!r}", f"{key} = {value!r}")
    path = folder / name
    path.write_text(text)
    return path


def garbage_hdf5(path: Path, seed: int) -> Path:
    rng = random.Random(seed)
    path.write_bytes(SIGNATURE + bytes(rng.randrange(256) for _ in range(4096)))
    return path


@pytest.mark.parametrize("seed", range(4))
def test_hdf5_signature_then_garbage(tmp_path, capsys, seed):
    bad = garbage_hdf5(tmp_path / "bad.h5", seed)
    for argv in (["info", str(bad)], ["upscale", str(bad), "-o", str(tmp_path / "p.h5")],
                 ["run", str(couette_config(tmp_path)), "--resume", str(bad)]):
        assert str(bad) in one_line_error(argv, capsys)


def test_output_naming_a_folder(tmp_path, capsys, run_file, profiles_file):
    folder = tmp_path / "out"
    folder.mkdir()
    line = one_line_error(["run", str(couette_config(tmp_path)), "-o", str(folder)], capsys)
    assert "folder" in line
    line = one_line_error(["upscale", str(run_file), "-o", str(folder)], capsys)
    assert "folder" in line
    line = one_line_error(["fit", str(profiles_file), "-o", str(folder)], capsys)
    assert "folder" in line


def test_folder_given_as_input(tmp_path, capsys):
    assert "folder" in one_line_error(["fit", str(tmp_path)], capsys)
    assert "folder" in one_line_error(["plot", "beta", str(tmp_path), "-o", str(tmp_path / "f")],
                                      capsys)


def test_checkpoint_of_another_scene(tmp_path, capsys):
    config = couette_config(tmp_path)
    dem_chk = tmp_path / "dem.chk.h5"
    # a checkpoint with the state layout of a DEM scene and no scene kind recorded
    save_checkpoint(dem_chk, {"model": {"dem": {"time": 0.0}},
                              "simulation": {"time": 0.0, "iteration": 0, "schedules": {}}})
    line = one_line_error(["run", str(config), "--resume", str(dem_chk)], capsys)
    assert str(dem_chk) in line and "state of this scene" in line
    save_checkpoint(dem_chk, {"model": {}, "simulation": {"time": 0.0}},
                    {"scene_kind": "dem_bed"})
    line = one_line_error(["run", str(config), "--resume", str(dem_chk)], capsys)
    assert "'dem_bed' scene" in line and "'couette' scene" in line


def test_info_says_what_a_file_is(tmp_path, capsys, profiles_file):
    empty = tmp_path / "empty.h5"
    empty.write_bytes(b"")
    line = one_line_error(["info", str(empty)], capsys)
    assert "empty" in line and "[scene]" not in line
    line = one_line_error(["info", str(profiles_file)], capsys)
    assert "profiles file" in line
    chk = tmp_path / "c.chk.h5"
    save_checkpoint(chk, {"x": 1})
    assert "checkpoint" in one_line_error(["info", str(chk)], capsys)
    import h5py

    with h5py.File(tmp_path / "blank.h5", "w"):
        pass
    assert "empty HDF5 file" in one_line_error(["info", str(tmp_path / "blank.h5")], capsys)


def test_existing_outputs_are_kept_without_overwrite(tmp_path, capsys, run_file, profiles_file):
    config = couette_config(tmp_path)
    output = tmp_path / "c.h5"
    output.write_bytes(b"earlier results")
    assert "--overwrite" in one_line_error(["run", str(config)], capsys)
    assert output.read_bytes() == b"earlier results"

    profiles = tmp_path / "p.h5"
    profiles.write_bytes(b"earlier profiles")
    assert "--overwrite" in one_line_error(["upscale", str(run_file), "-o", str(profiles)], capsys)
    assert profiles.read_bytes() == b"earlier profiles"
    assert main(["upscale", str(run_file), "-o", str(profiles), "--overwrite"]) == 0

    fits = tmp_path / "fits.json"
    fits.write_text("earlier fits")
    assert "--overwrite" in one_line_error(["fit", str(profiles_file), "-o", str(fits)], capsys)
    assert fits.read_text() == "earlier fits"
    assert main(["fit", str(profiles_file), "-o", str(fits), "--overwrite"]) == 0
    assert json.loads(fits.read_text())["format"] == "bedload-fits"


def fresh_checkpoint(config: Path) -> Path:
    """The checkpoint a run of ``config`` writes, taken from the freshly built simulation."""
    simulation = build_simulation(load_config(config))
    return simulation.write_checkpoint()


def test_resume_with_changed_physics_is_refused(tmp_path, capsys, monkeypatch):
    checkpoint = fresh_checkpoint(couette_config(tmp_path))
    changed = couette_config(tmp_path, "changed.toml", viscosity=2.0)
    line = one_line_error(["run", str(changed), "--resume", str(checkpoint)], capsys)
    assert "fluid.viscosity = 2.0" in line and "1.0" in line and "--allow-config-change" in line

    # t_end, outputs and intervals may change on a resume
    longer = tmp_path / "longer.toml"
    longer.write_text(changed.read_text().replace("viscosity = 2.0", "viscosity = 1.0")
                      .replace("t_end = 0.1", "t_end = 0.2"))
    resumed: list[list] = []
    monkeypatch.setattr(Simulation, "run",
                        lambda self, resume=None: resumed.append(self.config_changes))
    assert main(["run", str(longer), "--resume", str(checkpoint)]) == 0
    assert main(["run", str(changed), "--resume", str(checkpoint),
                 "--allow-config-change"]) == 0
    assert resumed == [[], [{"key": "fluid.viscosity", "old": 1.0, "new": 2.0, "time": 0.0}]]


def test_allowed_config_changes_are_recorded_in_the_run_file(tmp_path):
    path = tmp_path / "run.h5"
    with RunWriter.create(path, attrs={}, scales={}, geometry={}, series=["e"]) as writer:
        writer.append_series(0.0, {"e": 1.0})
        writer.append_series(1.0, {"e": 2.0})
    change = {"key": "fluid.viscosity", "old": 1.0, "new": 2.0, "time": 0.5}
    RunWriter.resume(path, 0.5, config_changes=[change]).close()
    RunWriter.resume(path, 0.5, config_changes=[{**change, "old": 2.0, "new": 3.0}]).close()
    with open_run(path) as run:
        recorded = json.loads(run.attrs["config_changes"])
        assert run.series["t"].tolist() == [0.0]
    assert recorded == [change, {**change, "old": 2.0, "new": 3.0}]
