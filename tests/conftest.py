"""Shared test helpers."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from bedload.io.checkpoint import load_checkpoint, save_checkpoint

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def write_config(tmp_path: Path):
    """Write TOML text to a file in ``tmp_path`` and return its path."""

    def write(text: str, name: str = "case.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


BEDLOAD_MINIMAL = """
[scene]
kind = "bedload_couette"
[run]
t_end = 10.0
"""


def run_file_datasets(path: Path) -> dict[str, np.ndarray]:
    """Every dataset of an HDF5 file by its path (what a bit-for-bit comparison of run files
    compares)."""
    out: dict[str, np.ndarray] = {}

    def keep(key: str, obj: object) -> None:
        if isinstance(obj, h5py.Dataset):
            out[key] = obj[()]

    with h5py.File(path, "r") as f:
        f.visititems(keep)
    return out


TINY_BEDLOAD = """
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
"""The demo's physics (Re_p = 1, θ = 0.67, r = 2.5) on a 3 × 4 × 3 d box at d/Δx = 4: the
bedload scenes' end-to-end case (tests/scenes/test_bedload_scene.py, tests/unresolved/test_bedload_unresolved.py)."""



def tiny_config(tmp_path: Path, name: str, kind: str = "bedload_couette") -> Path:
    """``TINY_BEDLOAD`` of scene ``kind`` writing ``<name>.h5``, as ``<name>.toml`` in ``tmp_path``."""
    path = tmp_path / f"{name}.toml"
    path.write_text(TINY_BEDLOAD.format(output=tmp_path / f"{name}.h5")
                    .replace('"bedload_couette"', f'"{kind}"'))
    return path


class Interrupted(Exception):
    """Stands for a killed process: raised by a callback after the first checkpoint."""


def interrupted_run(config: Path) -> Path:
    """Run ``config`` (``TINY_BEDLOAD``) until a step past t = 0.3 after its first checkpoint,
    as a killed process would stop, and return that checkpoint."""
    from bedload import build_simulation, load_config
    from bedload.simulation import Schedule

    simulation = build_simulation(load_config(config))

    def interrupt(sim) -> None:
        if sim.last_good_checkpoint is not None and sim.model.time > 0.3:
            raise Interrupted

    simulation.add_callback("interrupt", Schedule(every=1), interrupt)
    with pytest.raises(Interrupted):
        simulation.run()
    assert simulation.model.time < 0.5  # stopped between the first and the second checkpoint
    return simulation.last_good_checkpoint


def advance(model, steps, dt=0.02):
    """``steps`` coupled steps of ``dt``."""
    for _ in range(steps):
        model.time_step(dt)


def flat(state, prefix=""):
    """The leaves of a nested state dict by their slash-joined keys."""
    out = {}
    for k, v in state.items():
        if isinstance(v, dict):
            out.update(flat(v, prefix + k + "/"))
        else:
            out[prefix + k] = v
    return out


def restarted_state_matches(make, path):
    """Six steps straight against three, a checkpoint at ``path``, a fresh ``make()`` loading it
    and three more: every array of the two end states equal bit for bit. Returns the straight
    run's model and its state after three steps."""
    straight = make()
    advance(straight, 6)
    first = make()
    advance(first, 3)
    saved = first.state()
    save_checkpoint(path, saved)
    resumed = make()
    resumed.load_state(load_checkpoint(path))
    advance(resumed, 3)
    a, b = flat(straight.state()), flat(resumed.state())
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(np.asarray(a[key]), np.asarray(b[key])), key
    return straight, saved
