"""`bedload upscale`: the command, the profiles file, and one-line errors on bad input."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT

from bedload.cli import main
from bedload.upscaling import open_profiles, upscale
from bedload.upscaling.synthetic import hydrostatic_bed


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return hydrostatic_bed(tmp_path_factory.mktemp("run") / "bed.h5",
                           times=np.arange(540.0, 601.0, 5.0), layers=4)


def test_command_writes_a_readable_profiles_file(run, tmp_path, capsys):
    out = tmp_path / "p.h5"
    assert main(["upscale", str(run), "--hg", "0.5", "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    ds = open_profiles(out)
    ref = upscale(run, hg=0.5)
    assert ds.attrs["t0"] == 550.0 and ds.attrs["t1"] == 600.0 and ds.attrs["samples"] == 11
    assert ds.static.dtype == bool and ds.near_wall.dtype == bool
    for name in ("phi", "Sigma_p_yy", "K", "zeta_b_p_y", "phi_lo", "q_conv"):
        np.testing.assert_array_equal(ds[name].values, ref[name].values)
    assert ds.attrs["hg"] == 0.5 and ds.attrs["source_run"] == str(run)
    assert ds.phi.attrs["equation"] == "13"


def test_window_and_samples(run):
    ds = upscale(run, hg=1.0, window=(560.0, 600.0), samples=3)
    np.testing.assert_array_equal(ds.t_sample.values, [560.0, 580.0, 600.0])
    one = upscale(run, hg=1.0, window=(580.0, 580.0))  # a single snapshot: profiles, no band
    np.testing.assert_array_equal(one.t_sample.values, [580.0])
    assert np.isfinite(one.phi.values).any() and np.isnan(one.phi_lo.values).all()


@pytest.mark.parametrize("argv, message", [
    (["--hg", "0.05"], "below the grid spacing"),
    (["--window", "700", "800"], "no snapshot in the window"),
    (["--window", "550", "600", "--samples", "50"], "holds only 11"),
])
def test_bad_input_is_one_line(run, capsys, argv, message):
    assert main(["upscale", str(run), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_short_run_asks_for_a_window(tmp_path, capsys):
    short = hydrostatic_bed(tmp_path / "short.h5", layers=2)
    assert main(["upscale", str(short)]) == 2
    assert "--window" in capsys.readouterr().err


def test_not_a_run_file(tmp_path, capsys):
    bad = tmp_path / "bad.h5"
    bad.write_text("not hdf5")
    assert main(["upscale", str(bad)]) == 2
    assert "not an HDF5 file" in capsys.readouterr().err
    assert main(["upscale", str(tmp_path / "missing.h5")]) == 2
    profiles = tmp_path / "p.h5"
    upscale(hydrostatic_bed(tmp_path / "bed.h5", layers=2), window=(0.0, 1.0), output=profiles)
    assert main(["upscale", str(profiles)]) == 2  # a profiles file is not a run file
    assert "not a bedload run file" in capsys.readouterr().err


def test_python_api_spellings(run):
    import bedload

    first = bedload.upscale(run, hg=1.0)  # imports bedload.upscaling, which rebinds nothing
    second = bedload.upscale(run, hg=1.0)
    assert callable(bedload.upscale) and not isinstance(bedload.upscale, type(bedload))
    np.testing.assert_array_equal(first.phi.values, second.phi.values)


def test_figure_families_draw(run, tmp_path):
    out = tmp_path / "p.h5"
    upscale(run, hg=1.0, output=out)
    figs = tmp_path / "figs"
    expected = 0
    for family, count in (("profiles", 1), ("flux", 1), ("balances", 4), ("hg-sensitivity", 1)):
        assert main(["plot", family, str(out), "-o", str(figs)]) == 0
        expected += count
        assert len(list(figs.glob("*.png"))) == expected, family
    written = sorted(figs.glob("*.png"))
    assert all(p.stat().st_size > 5000 for p in written)


def test_bench_scene_quick():
    from bedload.bench import all_scenes

    entries = all_scenes()["upscale"](True)
    assert [e["snapshots"] for e in entries] == [20, 20]
    assert entries[1]["output_heights"] == 4 * entries[0]["output_heights"]
    assert all(e["wall_s"] > 0 and e["particles"] == 186 for e in entries)


def test_docs_list_every_variable():

    from bedload.upscaling.variables import markdown_table

    doc = ROOT / "docs" / "profiles.md"
    assert markdown_table() in doc.read_text(encoding="utf8"), "regenerate the table"
