"""The benchmark scenes run in their quick form (nothing saved; no wall time is asserted)."""

from __future__ import annotations

import pytest

from bedload.bench import run_bench


@pytest.mark.parametrize("scene", ["coupled", "fft", "viscous"])
def test_quick_bench_scene_runs(scene, tmp_path):
    result = run_bench([scene], quick=True, directory=tmp_path)
    entries = result["scenes"]
    assert entries and all(e["scene"] == scene for e in entries)
    assert not list(tmp_path.iterdir())  # quick runs write no result file
    if scene == "coupled":  # the loop's own scopes, and a remainder that is the rest of the step
        scopes = {"markers", "predictor", "forcing", "viscous_solves", "projections", "loads",
                  "dem", "other"}
        for e in entries:
            assert set(e["breakdown"]) >= scopes
            parts = sum(v for k, v in e["breakdown"].items() if k != "output_per_snapshot")
            assert parts == pytest.approx(e["ms_per_step"], rel=1e-9)
            assert min(e["breakdown"][k] for k in scopes - {"other"}) > 0
            assert e["ratio_to_floor"] == pytest.approx(e["ms_per_step"] / e["floor_ms_per_step"])
            assert e["floor_arrays"] >= 20  # velocity, pressure, explicit terms, work, force
    if scene == "viscous":  # each scheme at the Δt it allows (equal on the quick form's d/Δx = 5 box)
        by_scheme = {(e["viscous_scheme"], e["markers_every_substep"]): e for e in entries
                     if e["y_growth"] == 1.0}
        assert set(by_scheme) == {("y", True), ("explicit", True), ("factored", True), ("all", True),
                                  ("factored", False)}
        stretched = [e for e in entries if e["y_growth"] > 1.0]
        assert len(stretched) == 1 and stretched[0]["cells"] < by_scheme[("y", True)]["cells"]
        for scheme in ("factored", "all"):
            assert by_scheme[(scheme, True)]["dt"] >= 0.999 * by_scheme[("y", True)]["dt"]


def test_ibm_kernel_times_covers_the_three_pieces():
    """The kernel-comparison tool of docs/coupling.md runs and times each IBM piece (no value
    of the times is asserted)."""
    import math

    from bedload.bench.coupled import ibm_kernel_times

    times = ibm_kernel_times(repeats=1)
    assert set(times) == {"forcing", "markers", "moments"}
    assert all(math.isfinite(t) and t >= 0.0 for t in times.values())


def test_benchmark_results_ship_inside_the_package():
    """``bedload info``'s estimate reads them, so they live in the package (package data),
    not beside a source checkout."""
    import tomllib
    from pathlib import Path

    import bedload
    from bedload.bench import results_dir

    package = Path(bedload.__file__).resolve().parent
    assert results_dir().is_relative_to(package) and (results_dir() / "coupled.json").exists()
    pyproject = tomllib.loads((package.parents[1] / "pyproject.toml").read_text())
    globs = pyproject["tool"]["setuptools"]["package-data"]["bedload"]
    relative = (results_dir() / "coupled.json").relative_to(package)
    assert any(relative.match(g) for g in globs)


def test_the_floors_triad_and_the_arrays_it_streams():
    """The triad computes a + s b; the walk finds each large float64 array once, in nested
    bedload objects and in lists, and skips small or foreign ones."""
    import numpy as np

    from bedload.bench._floor import field_arrays, triad

    out, a, b = np.empty(1000), np.arange(1000.0), np.ones(1000)
    triad(out, a, b, 0.5)
    np.testing.assert_array_equal(out, a + 0.5)

    class Holder:
        pass

    class Foreign:
        pass

    Holder.__module__ = "bedload.holder"  # the walk enters bedload's objects only
    inner, outer, foreign = Holder(), Holder(), Foreign()
    inner.work = [np.zeros((10, 10)), np.zeros(5)]
    foreign.hidden = np.zeros(1000)
    outer.inner, outer.field, outer.ints, outer.foreign = inner, np.ones(100), np.ones(100, int), foreign
    outer.alias = outer.field
    assert sorted(x.size for x in field_arrays(outer, 100)) == [100, 100]


def test_the_median_round_is_kept_with_every_rounds_value():
    from bedload.bench.coupled import median_round

    rounds = [{"ms_per_step": v, "load_average_1min": 1.0 + i, "label": f"r{i}"}
              for i, v in enumerate((30.0, 10.0, 20.0))]
    entry = median_round(rounds)
    assert entry["label"] == "r2" and entry["ms_per_step"] == 20.0
    assert entry["ms_per_step_rounds"] == [30.0, 10.0, 20.0] and entry["rounds"] == 3
    assert entry["load_average_rounds"] == [1.0, 2.0, 3.0]


def test_bench_help_names_every_registered_scene():
    from bedload.bench import all_scenes
    from bedload.cli import build_parser

    parser = build_parser(["bench", "--help"])
    bench = next(a for a in parser._subparsers._group_actions[0].choices["bench"]._actions
                 if a.dest == "scenes")
    named = {n.strip() for n in bench.help.split("(")[0].split(",")}
    assert named == set(all_scenes())
