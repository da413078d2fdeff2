"""`bedload fit` and the rheology figure families, on synthetic profiles files."""

import json

import h5py
import numpy as np
import pytest

from bedload.cli import main
from bedload.plots import all_families
from bedload.rheology.profiles import write_profiles
from bedload.rheology.synthetic import SyntheticTruth, synthetic_profiles

CASES = [(0.1, 0.22), (0.1, 0.67), (1.0, 0.33), (1.0, 0.67), (10.0, 0.4), (10.0, 0.67)]
FAMILIES = ["fluid-viscosity", "beta", "granular", "mixture-viscosity", "phi-m",
            "mixture-friction", "friction-viscosity", "mixture-models"]


@pytest.fixture(scope="module")
def profile_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("profiles")
    paths = []
    for seed, (re_p, theta) in enumerate(CASES):
        p = synthetic_profiles(SyntheticTruth(re_p=re_p, theta=theta), seed=seed)
        paths.append(write_profiles(folder / f"case{seed}.h5", p.y, p.variables, p.attrs))
    return paths


@pytest.fixture(scope="module")
def fits_file(profile_files, tmp_path_factory):
    out = tmp_path_factory.mktemp("fits") / "fits.json"
    assert main(["fit", *map(str, profile_files), "-o", str(out)]) == 0
    return out


def test_fit_writes_the_documented_layout(fits_file):
    data = json.loads(fits_file.read_text())
    assert data["format"] == "bedload-fits" and data["version"] == 1
    assert data["confidence"] == 0.95
    assert len(data["cases"]) == len(CASES)
    for case, (re_p, theta) in zip(data["cases"], CASES, strict=False):
        assert (case["Re_p"], case["theta"]) == (re_p, theta)
        assert set(case["fits"]) == {"beta", "phi_m", "phi_k", "mu_k"}
        beta = case["fits"]["beta"]
        assert beta["range"] == {"phi": [0.01, 0.5]}
        par = beta["parameters"]["beta"]
        assert par["ci_low"] < SyntheticTruth(re_p=re_p, theta=theta).beta_value < par["ci_high"]
        assert beta["n_points"] > 10 and beta["residual_rms"] > 0
    assert set(data["global"]) == {"beta_scaling", "phi_k", "mu_k"}
    scaling = data["global"]["beta_scaling"]["parameters"]
    assert scaling["a"]["ci_low"] < 0.85 < scaling["a"]["ci_high"]
    assert data["errors"] == []


def test_one_case_has_no_global_fits(profile_files, tmp_path, capsys):
    out = tmp_path / "one.json"
    assert main(["fit", str(profile_files[3]), "-o", str(out)]) == 0
    assert json.loads(out.read_text())["global"] == {}
    assert "beta = " in capsys.readouterr().out


def test_bad_input_is_one_line_and_exit_2(profile_files, tmp_path, capsys):
    assert main(["fit", str(tmp_path / "missing.h5"), "-o", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such file" in err
    broken = tmp_path / "nan.h5"
    with h5py.File(profile_files[3], "r") as src, h5py.File(broken, "w") as dst:
        for name in src:
            dst[name] = src[name][()]
        for key, value in src.attrs.items():
            dst.attrs[key] = value
        eta = dst["eta_eq_f"][()]
        eta[np.flatnonzero((dst["phi"][()] > 0.2) & (dst["phi"][()] < 0.4))] = np.nan
        del dst["eta_eq_f"]
        dst["eta_eq_f"] = eta
    assert main(["fit", str(broken), "-o", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "non-finite" in err and "eta_eq_f" in err
    out = tmp_path / "kept.json"
    assert main(["fit", str(broken), "--keep-going", "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert "error" in data["cases"][0]["fits"]["beta"]
    assert "parameters" in data["cases"][0]["fits"]["phi_k"]
    assert len(data["errors"]) == 1


def test_windows_from_the_command_line(profile_files, tmp_path):
    out = tmp_path / "w.json"
    args = ["fit", str(profile_files[3]), "--beta-phi", "0.05", "0.4", "--granular-k", "1e-4",
            "10", "--correlation-length", "0.5", "-o", str(out)]
    assert main(args) == 0
    data = json.loads(out.read_text())
    assert data["cases"][0]["fits"]["beta"]["range"] == {"phi": [0.05, 0.4]}
    assert data["cases"][0]["fits"]["mu_k"]["range"]["K"] == [1e-4, 10.0]
    assert data["settings"]["correlation_length"] == 0.5


def test_every_rheology_family_is_registered_and_draws(profile_files, fits_file, tmp_path):
    pytest.importorskip("matplotlib")
    assert set(FAMILIES) <= set(all_families())
    for family in FAMILIES:
        folder = tmp_path / family
        assert main(["plot", family, *map(str, profile_files), str(fits_file), "-o",
                     str(folder)]) == 0
        written = list(folder.glob("*.png"))
        assert len(written) == 1 and written[0].stat().st_size > 10_000


def test_fits_only_families_need_a_fits_file(profile_files, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    assert main(["plot", "beta", str(profile_files[0]), "-o", str(tmp_path)]) == 2
    assert "needs a fits file" in capsys.readouterr().err
