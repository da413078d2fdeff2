"""The DEM scene kinds (dem_bed, dem_collision): configs, errors and run files."""

from __future__ import annotations

import re
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import ROOT

from bedload import build_simulation, load_config
from bedload.config import loads_config
from bedload.errors import ConfigError


def test_shipped_configs_load() -> None:
    bed = load_config(ROOT / "configs" / "dem_bed.toml")
    assert bed.kind == "dem_bed" and bed["grains"]["count"] == 170
    assert bed.derived["dt_dem"] == pytest.approx(1e-3 / 50)
    for name in ("dem_bed", "dem_collision"):
        assert load_config(ROOT / "configs" / "validation" / f"{name}.toml").kind == name


def test_box_too_small_is_one_clear_error() -> None:
    text = '[scene]\nkind = "dem_bed"\n[run]\nt_end = 1.0\n[grains]\ncount = 10\n[box]\nlx = 2.0\n'
    with pytest.raises(ConfigError, match="box.lx"):
        loads_config(text)


def test_small_bed_settles_and_is_saved(tmp_path: Path) -> None:
    out = tmp_path / "bed.h5"
    text = (ROOT / "configs" / "dem_bed.toml").read_text()
    config = loads_config(text).replace(
        run={"output": str(out), "snapshot_interval": 2.0},
        grains={"count": 40}, contact={"t_col": 1e-2},
    )
    build_simulation(config).run()
    with h5py.File(out) as f:
        n = f["particles/diameter"].shape[0]
        assert f.attrs["scene_kind"] == "dem_bed"
        assert f["particles/mobile"][:].sum() == 40
        assert f["particles/position"].shape[1:] == (n, 3)
        assert f["particles/contact_moment"].shape[1:] == (n, 3, 3)
        offsets = f["contacts/offsets"][:]
        assert offsets[-1] == f["contacts/pairs"].shape[0] > 0
        assert f["snapshots/t"].shape[0] == f["particles/position"].shape[0] >= 2
        assert f["series/kinetic_energy"][-1] < 1e-6 * 40 * 2.5 * np.pi / 6 * 1.5
        top = f["particles/position"][-1, :, 1].max()
        # static equilibrium of the last snapshot, from its contact list and the weights
        last = slice(offsets[-2], offsets[-1])
        mass = 2.5 * np.pi / 6 * f["particles/diameter"][:] ** 3
        net = np.zeros((n, 3))
        net[:, 1] -= mass
        for (i, j), force in zip(f["contacts/pairs"][last], f["contacts/force"][last], strict=False):
            net[i] += force
            if j >= 0:
                net[j] -= force
        free = f["particles/mobile"][:] == 1
    assert np.max(np.linalg.norm(net[free], axis=1) / mass[free]) < 1e-3
    assert 2.0 < top < 5.0  # 40 grains on 16 d^2: about 2.5 d of bed


def test_collision_scene_writes_the_rebound(tmp_path: Path) -> None:
    out = tmp_path / "collision.h5"
    config = load_config(ROOT / "configs" / "validation" / "dem_collision.toml").replace(
        run={"output": str(out)}, collision={"angle_deg": 0.0})
    build_simulation(config).run()
    with h5py.File(out) as f:
        v = f["particles/velocity"][-1, 0]
    assert v[1] == pytest.approx(0.7, rel=5e-3)


def test_collision_scene_gravity_acts_during_the_flight(tmp_path: Path) -> None:
    """[collision] gravity = 1: after the rebound the normal velocity drops by g t (exact for
    the Gear scheme under a constant force); without it, it stays as it left the wall."""
    rebound = {}
    for gravity in (0.0, 1.0):
        out = tmp_path / f"g{gravity:g}.h5"
        config = load_config(ROOT / "configs" / "validation" / "dem_collision.toml").replace(
            run={"output": str(out), "t_end": 0.1, "snapshot_interval": 0.05},
            collision={"angle_deg": 0.0, "gravity": gravity})
        build_simulation(config).run()
        with h5py.File(out) as f:
            times = f["snapshots/t"][:]
            v = f["particles/velocity"][:, 0, 1]
            assert f["scales"].attrs["g"][1] == -gravity
        rebound[gravity] = (times, v)
    times, v0 = rebound[0.0]
    _, v1 = rebound[1.0]
    assert v0[-1] == pytest.approx(v0[-2], abs=1e-12)
    assert v1[-2] - v1[-1] == pytest.approx(1.0 * (times[-1] - times[-2]), rel=1e-9)


def test_checkpoints_need_the_io_package_or_work(tmp_path: Path) -> None:
    config = load_config(ROOT / "configs" / "validation" / "dem_collision.toml").replace(
        run={"output": str(tmp_path / "c.h5"), "checkpoint_interval": 1e-3})
    try:
        import bedload.io.checkpoint  # noqa: F401
    except ImportError:
        from bedload.errors import NotAvailableError

        with pytest.raises(NotAvailableError):
            build_simulation(config)
        return
    simulation = build_simulation(config)
    simulation.run()
    assert (tmp_path / "c.chk.h5").exists()


def test_outputs_land_on_their_times(tmp_path: Path) -> None:
    """Snapshots and checkpoints at their times although the DEM clock sums 25 000 sub-steps
    per model step (some 1e-11 off), and with a snapshot interval that is no multiple of Δt."""
    from bedload.io.checkpoint import load_checkpoint
    from bedload.io.runfile import open_run

    out = tmp_path / "bed.h5"
    config = load_config(ROOT / "configs" / "dem_bed.toml").replace(
        run={"output": str(out), "t_end": 3.0, "dt_max": 0.5, "snapshot_interval": 1.0,
             "series_interval": 0.5, "checkpoint_interval": 2.0},
        grains={"count": 40})
    build_simulation(config).run()
    with open_run(out) as run:
        np.testing.assert_allclose(run.snapshot_times, [0.0, 1.0, 2.0, 3.0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(run.series["t"], np.arange(7) * 0.5, rtol=0, atol=1e-9)
    assert load_checkpoint(tmp_path / "bed.chk.h5")["simulation"]["time"] == pytest.approx(2.0, abs=1e-9)
    config = config.replace(run={"snapshot_interval": 0.8, "series_interval": 0.0,
                                 "checkpoint_interval": 0.0})
    build_simulation(config).run()
    with open_run(out) as run:
        np.testing.assert_allclose(run.snapshot_times, [0.0, 0.8, 1.6, 2.4, 3.0], rtol=0, atol=1e-9)
        steps = np.diff(run.series["t"])
    # equal steps up to each output time, none longer than dt_max: no remnant step
    np.testing.assert_allclose(steps, [0.4] * 6 + [0.3] * 2, rtol=1e-9)


def _run_file_data(path: Path) -> dict[str, np.ndarray]:
    """Every dataset of a run file (its time axes, snapshots, contact lists, series)."""
    data: dict[str, np.ndarray] = {}
    with h5py.File(path) as f:
        f.visititems(lambda name, obj: data.__setitem__(name, obj[()])
                     if isinstance(obj, h5py.Dataset) else None)
    return data


def test_cli_run_resumed_from_a_checkpoint_equals_the_uninterrupted_run(tmp_path: Path) -> None:
    """`bedload run` to T vs `bedload run` to T/2 then `--resume` its checkpoint to T."""
    from bedload.cli import main
    from bedload.io.checkpoint import load_checkpoint

    text = (ROOT / "configs" / "dem_bed.toml").read_text()
    # 40 grains fall for sqrt(2 y_max) > 3: still falling and colliding at T = 2
    for key, value in (("count", "40"), ("t_col", "1e-2"), ("snapshot_interval", "0.5")):
        text = re.sub(rf"^{key} = .*$", f"{key} = {value}", text, count=1, flags=re.M)
    text = text.replace("[run]\n", "[run]\ncheckpoint_interval = 1.0\n", 1)
    full, half = tmp_path / "full.toml", tmp_path / "half.toml"
    full.write_text(re.sub(r"^t_end = .*$", "t_end = 2.0", text, count=1, flags=re.M))
    half.write_text(re.sub(r"^t_end = .*$", "t_end = 1.0", text, count=1, flags=re.M))
    assert load_config(full)["grains"]["count"] == 40 and load_config(half)["run"]["t_end"] == 1.0
    assert main(["run", str(full), "-o", str(tmp_path / "a.h5")]) == 0
    assert main(["run", str(half), "-o", str(tmp_path / "b.h5")]) == 0
    assert load_checkpoint(tmp_path / "b.chk.h5")["simulation"]["time"] == pytest.approx(1.0)
    assert main(["run", str(full), "-o", str(tmp_path / "b.h5"),
                 "--resume", str(tmp_path / "b.chk.h5")]) == 0

    a, b = (load_checkpoint(tmp_path / f"{k}.chk.h5") for k in "ab")
    assert a["simulation"]["time"] == pytest.approx(2.0)
    flat_a, flat_b = _flatten(a), _flatten(b)
    assert flat_a.keys() == flat_b.keys()
    for key, value in flat_a.items():
        assert np.array_equal(value, flat_b[key]), key
    ra, rb = _run_file_data(tmp_path / "a.h5"), _run_file_data(tmp_path / "b.h5")
    assert ra.keys() == rb.keys()
    np.testing.assert_allclose(ra["snapshots/t"], [0.0, 0.5, 1.0, 1.5, 2.0], atol=1e-12)
    assert ra["series/t"].shape == (5,) and ra["contacts/pairs"].shape[0] > 0
    for key, value in ra.items():
        assert np.array_equal(value, rb[key]), key


def _flatten(tree: dict, prefix: str = "") -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{key}/"))
        else:
            out[prefix + key] = np.asarray(value)
    return out


@pytest.mark.parametrize("slope_deg, rolls", [(20.0, True), (50.0, False)])
def test_grain_on_a_slope_rolls_or_slides_as_the_closed_forms_say(tmp_path, slope_deg, rolls):
    """[collision] slope_deg tilts gravity: a sphere on a plane inclined by α with friction μ
    rolls without slipping at a = (5/7) g sin α while tan α <= (7/2) μ, and slides at
    a = g (sin α − μ cos α) beyond (μ = 0.25: the limit is 41.2°)."""
    import math

    out = tmp_path / "slope.h5"
    config = load_config(ROOT / "configs" / "validation" / "dem_collision.toml").replace(
        run={"output": str(out), "t_end": 2.0, "snapshot_interval": 0.25, "dt_max": 0.01},
        collision={"angle_deg": 0.0, "speed": 0.01, "gravity": 1.0, "slope_deg": slope_deg})
    build_simulation(config).run()
    with h5py.File(out) as f:
        t = f["snapshots/t"][:]
        v = f["particles/velocity"][:, 0, 0]
        slip = v + 0.5 * f["particles/omega"][:, 0, 2]  # contact-point velocity, R = d/2
    alpha = math.radians(slope_deg)
    expected = 5.0 / 7.0 * math.sin(alpha) if rolls else math.sin(alpha) - 0.25 * math.cos(alpha)
    late = t >= 0.5
    acceleration = np.polyfit(t[late], v[late], 1)[0]
    assert acceleration == pytest.approx(expected, rel=5e-3)
    assert (np.max(np.abs(slip[late])) < 1e-3) == rolls
