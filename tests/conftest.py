"""Shared test helpers."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest

from bedload.io.checkpoint import load_checkpoint, save_checkpoint
from bedload.io.runfile import RunWriter
from bedload.scenes.bedload_couette import tiny_case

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


TINY_OUTPUTS = {"snapshot_interval": 0.1, "series_interval": 0.05, "checkpoint_interval": 0.25}
"""The output cadence of the end-to-end runs of ``tiny_case`` (to t = 0.6): seven snapshots, a
checkpoint every 0.25 (``interrupted_run`` stops after the first)."""


def tiny_text(output: Path | str, **changes: Mapping[str, Any]) -> str:
    """``tiny_case`` writing ``output`` at the cadence of ``TINY_OUTPUTS``, with ``changes``
    (section name → keys) merged in."""
    run = {"output": str(output), **TINY_OUTPUTS, **changes.pop("run", {})}
    return tiny_case(run=run, **changes)


def tiny_config(tmp_path: Path, name: str, kind: str = "bedload_couette",
                **changes: Mapping[str, Any]) -> Path:
    """``tiny_text`` of scene ``kind`` writing ``<name>.h5``, as ``<name>.toml`` in ``tmp_path``."""
    path = tmp_path / f"{name}.toml"
    path.write_text(tiny_text(tmp_path / f"{name}.h5", scene={"kind": kind}, **changes))
    return path


class Interrupted(Exception):
    """Stands for a killed process: raised by a callback after the first checkpoint."""


def interrupted_run(config: Path) -> Path:
    """Run ``config`` (``tiny_config``) until a step past t = 0.3 after its first checkpoint,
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


# -- a toy run file: N particles, NY planes (the run-file and `bedload info` tests) --------

N = 6
NY = 8


def layout() -> dict:
    """The ``RunWriter.create`` keywords of the toy run file."""
    return dict(
        attrs={"scene_kind": "toy", "seed": 7, "config_text": "[scene]\nkind = 'toy'\n"},
        scales={"rho_f": 1.0, "eta_f": 0.5, "density_ratio": 2.5, "d": 1.0, "g": (0.0, -1.0, 0.0)},
        geometry={"box": (4.0, 20.0, 4.0), "dx": 0.1, "periodic": (True, False, True), "ny": NY},
        derived={"Re_p": 1.0, "theta": 0.67},
        static={"particles/diameter": np.linspace(0.95, 1.05, N),
                "particles/mobile": np.ones(N, np.int8), "planes/y": np.arange(NY) + 0.5},
        snapshots={"particles/position": ((N, 3), "f8"), "particles/stresslet": ((N, 3, 3), "f8"),
                   "planes/eps": ((NY,), "f8")},
        ragged={"contacts": {"pairs": ((2,), "i8"), "force": ((3,), "f8")}},
        fields={"u": ((4, NY, 4), "f8")},
        series=["q", "kinetic_energy"],
    )


def snapshot_data(k: int) -> dict:
    """Snapshot ``k`` of the toy run (``k % 4`` contacts)."""
    m = k % 4
    return {
        "particles/position": k + np.arange(N * 3, dtype=float).reshape(N, 3),
        "particles/stresslet": np.full((N, 3, 3), -k, float),
        "planes/eps": np.full(NY, 0.5 * k),
        "contacts/pairs": np.full((m, 2), k, np.int64),
        "contacts/force": np.full((m, 3), 2.0 * k),
    }


def check_snapshot(run, k: int) -> None:
    """Snapshot ``k`` of an open toy run file equals ``snapshot_data(k)``."""
    got = run.snapshot(k)
    assert got["t"] == 0.25 * k
    for name, value in snapshot_data(k).items():
        np.testing.assert_array_equal(got[name], value, err_msg=f"snapshot {k} {name}")


def write_run(path: Path, snapshots: int = 5, series_per_snapshot: int = 3) -> None:
    """A toy run file: ``snapshots`` snapshots 0.25 apart, ``series_per_snapshot`` series rows
    each, fields at every other snapshot."""
    with RunWriter.create(path, **layout()) as w:
        for k in range(snapshots):
            for j in range(series_per_snapshot):
                t = 0.25 * k + j * 0.25 / series_per_snapshot
                w.append_series(t, {"q": t * 2, "kinetic_energy": -t})
            w.append_snapshot(0.25 * k, snapshot_data(k))
            if k % 2 == 0:
                w.append_fields(0.25 * k, {"u": np.full((4, NY, 4), float(k))})


@pytest.fixture
def one_thread():
    """numba on one thread for the test (``pytestmark = pytest.mark.usefixtures("one_thread")``):
    the kernels' results do not depend on the count, and on small grids a parallel region
    costs more than it saves."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)
