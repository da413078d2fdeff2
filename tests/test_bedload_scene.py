"""The coupled ``bedload_couette`` scene end to end on a tiny box: a run interrupted after a
checkpoint and resumed with ``bedload run --resume`` writes the same run file, bit for bit, as
the uninterrupted run, and the resumed run does not repeat the initialisation."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

import bedload.coupling
from bedload import build_simulation, load_config
from bedload.cli import main
from bedload.simulation import Schedule

TINY = """
[scene]
kind = "bedload_couette"
[run]
t_end = 0.6
output = "{output}"
snapshot_interval = 0.1
series_interval = 0.05
checkpoint_interval = 0.25
threads = 1
[geometry]
box = [3.0, 4.0, 3.0]
fluid_thickness = 2.0
[particles]
count = 12
[grid]
cells_per_d = 4
[init]
couette_max_time = 1.0
"""
"""The demo's physics (Re_p = 1, θ = 0.67, r = 2.5) on a 3 × 4 × 3 d box at d/Δx = 4."""


class Interrupted(Exception):
    """Stands for a killed process: raised by a callback after the first checkpoint."""


def tiny_config(tmp_path: Path, name: str) -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(TINY.format(output=tmp_path / f"{name}.h5"))
    return path


def run_file_datasets(path: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}

    def keep(key: str, obj: object) -> None:
        if isinstance(obj, h5py.Dataset):
            out[key] = obj[()]

    with h5py.File(path, "r") as f:
        f.visititems(keep)
    return out


def test_resumed_run_equals_the_uninterrupted_one_and_skips_the_initialisation(tmp_path, monkeypatch):
    assert main(["run", str(tiny_config(tmp_path, "whole"))]) == 0

    config = load_config(tiny_config(tmp_path, "cut"))
    simulation = build_simulation(config)

    def interrupt(sim) -> None:
        if sim.last_good_checkpoint is not None and sim.model.time > 0.3:
            raise Interrupted

    simulation.add_callback("interrupt", Schedule(every=1), interrupt)
    with pytest.raises(Interrupted):
        simulation.run()
    checkpoint = simulation.last_good_checkpoint
    assert simulation.model.time < 0.5  # stopped between the first and the second checkpoint

    def no_second_initialisation(*args) -> None:
        raise AssertionError("a resumed run repeated the initialisation")

    monkeypatch.setattr(bedload.coupling, "initialise_bedload", no_second_initialisation)
    assert main(["run", str(tiny_config(tmp_path, "cut")), "--resume", str(checkpoint)]) == 0

    whole, cut = run_file_datasets(tmp_path / "whole.h5"), run_file_datasets(tmp_path / "cut.h5")
    assert sorted(whole) == sorted(cut)
    assert len(whole["snapshots/t"]) == 7
    for key in whole:
        np.testing.assert_array_equal(cut[key], whole[key], err_msg=key)
