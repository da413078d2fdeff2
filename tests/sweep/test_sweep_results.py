"""The sweep record's results across cases (``bedload.sweep.results``) on small synthetic
per-case fits and profiles drawn with known laws whose parameters are not the paper's: (β₀, a)
of eq. (51) against a weighted straight-line fit made here with numpy, the granular laws of
eqs. (37)-(38) recovered exactly from noiseless profiles with the θ ≤ 0.22 case (drawn from
other laws) left out, φ_m's mean and interval against the t formula, the Table II scores
against the models written out here; failed and unreadable cases reported, not raised; the
docs section, ``bedload sweep --report`` and ``bedload plot sweep``."""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from bedload.cli import main
from bedload.data import published, published_for_case, published_values
from bedload.rheology import laws
from bedload.rheology.profiles import write_profiles
from bedload.rheology.synthetic import SyntheticSetup, SyntheticTruth, synthetic_profiles
from bedload.sweep import results

R = 2.5
BETA0, A = 0.42, 1.13  # eq. (51), not the paper's 0.565, 0.85
GRANULAR = {"phi_c": 0.59, "b": 0.85, "mu1": 0.3, "mu2": 0.9, "sqrt_k0": 0.25}  # not the paper's
OTHER_GRANULAR = {**GRANULAR, "b": 0.5, "mu2": 0.6}  # the θ = 0.22 case: left out of Fig. 11's fits
PHI_M = 0.6
NOISELESS = SyntheticSetup(noise_phi=0.0, noise_log_eta=0.0, noise_mu=0.0)
CASES = [(0.1, 0.22), (0.1, 0.5), (1.0, 0.33), (1.0, 0.67), (10.0, 0.4), (10.0, 0.67)]


def parameter(value: float, stderr: float) -> dict[str, float]:
    return {"value": value, "stderr": stderr, "ci_low": value - 2 * stderr, "ci_high": value + 2 * stderr}


def write_fits(path: Path, re_p: float, theta: float, source: Path, beta: float | None,
               beta_err: float = 0.05, phi_m: float = PHI_M) -> Path:
    """A per-case fits file in ``bedload fit``'s layout (docs/rheology.md), values given."""
    granular = OTHER_GRANULAR if theta <= 0.22 else GRANULAR
    fits = {
        "beta": ({"parameters": {"beta": parameter(beta, beta_err)}} if beta is not None
                 else {"error": "beta fit: no point in the window"}),
        "phi_m": {"parameters": {"phi_m": parameter(phi_m, 0.001)}},
        "phi_k": {"parameters": {k: parameter(granular[k], 0.01) for k in ("phi_c", "b")}},
        "mu_k": {"parameters": {k: parameter(granular[k], 0.01) for k in ("mu1", "mu2", "sqrt_k0")}},
    }
    case = {"source": str(source), "Re_p": re_p, "theta": theta, "density_ratio": R,
            "Ga": math.sqrt(re_p / theta), "hg": 1.0, "fits": fits}
    path.write_text(json.dumps({"format": "bedload-fits", "version": 1, "cases": [case], "global": {},
                                "errors": []}))
    return path


def outcome(name: str, fits: Path, profiles: Path, sittings: Path | None = None) -> dict:
    outputs = {"fits": str(fits), "profiles": str(profiles)}
    if sittings is not None:
        outputs["sittings"] = str(sittings)
    return {"case": name, "state": "done", "t_end": 1300.0, "t_reached": 1300.0, "outputs": outputs,
            "protocol": {"window": [550.0, 1300.0]}}


def x51(re_p: float, theta: float) -> float:
    return (R * theta * math.sqrt(re_p)) ** (2.0 / 3.0)


@pytest.fixture(scope="module")
def sweep_folder(tmp_path_factory) -> Path:
    """Six cases of noiseless synthetic profiles (the θ = 0.22 one from other granular laws)
    with their fits files (β of eq. 51 with BETA0, A; φ_m = PHI_M), a failed case, and the
    record of them in ``sweep.json``."""
    folder = tmp_path_factory.mktemp("sweep")
    outs = []
    for i, (re_p, theta) in enumerate(CASES):
        granular = OTHER_GRANULAR if theta <= 0.22 else GRANULAR
        truth = SyntheticTruth(re_p=re_p, theta=theta, beta0=BETA0, a=A, phi_m=PHI_M, **granular)
        p = synthetic_profiles(truth, NOISELESS, seed=i)
        profiles = write_profiles(folder / f"c{i}_profiles_hg1.h5", p.y, p.variables, p.attrs)
        fits = write_fits(folder / f"c{i}_fits.json", re_p, theta, profiles, BETA0 + A * x51(re_p, theta))
        sittings = folder / f"c{i}.sittings.json"
        sittings.write_text(json.dumps([{"wall_s": 3600.0}, {"wall_s": 1800.0}]))
        outs.append(outcome(f"c{i}", fits, profiles, sittings))
    outs.append({"case": "lost", "config": "lost.toml", "state": "failed",
                 "reason": "KilledWorker: all workers died"})
    results.write_record(folder, results.build_record(outs))
    return folder


@pytest.fixture(scope="module")
def record(sweep_folder) -> dict:
    return results.read_record(sweep_folder / results.RECORD_NAME)


def test_the_paper_values_file_is_the_source_of_laws_paper():
    rows = published_values()
    assert {v.key: v.value for v in rows if v.re_p is None} == laws.PAPER
    assert all(any(w in v.source for w in ("eq.", "Table", "Fig.", "Sec.", "Appendix")) for v in rows)
    assert published_for_case("beta", 1.0, 0.67).value == 1.71  # Sec. IV B 1
    assert published_for_case("beta", 1.0, 0.33) is None
    assert published("phi_m_mean").spread == 0.02  # Sec. IV B 3: 0.62 ± 0.02
    with pytest.raises(KeyError):
        published("no_such_value")


def test_beta0_and_a_across_cases_match_a_weighted_straight_line(tmp_path):
    """Per-case β off the line by known amounts, each with its own standard error: eq. (51)'s
    (β₀, a) and intervals are numpy's weighted fit with the covariance scaled by χ²/dof."""
    offsets = [0.03, -0.02, 0.01, -0.04, 0.02, 0.0]
    errs = [0.05, 0.08, 0.04, 0.1, 0.06, 0.05]
    outs, x, beta = [], [], []
    for i, ((re_p, theta), off, err) in enumerate(zip(CASES, offsets, errs, strict=True)):
        x.append(x51(re_p, theta))
        beta.append(BETA0 + A * x[-1] + off)
        fits = write_fits(tmp_path / f"c{i}_fits.json", re_p, theta, tmp_path / "none.h5", beta[-1], err)
        outs.append(outcome(f"c{i}", fits, tmp_path / "none.h5"))
    rec = results.build_record(outs)
    fitted = rec["global"]["beta_scaling"]["parameters"]
    (a, b0), cov = np.polyfit(x, beta, 1, w=1 / np.array(errs), cov=True)
    half = stats.t.ppf(0.975, len(x) - 2) * np.sqrt(np.diag(cov))
    assert fitted["beta0"]["value"] == pytest.approx(b0, abs=1e-8)
    assert fitted["a"]["value"] == pytest.approx(a, abs=1e-8)
    assert fitted["a"]["ci_high"] - fitted["a"]["value"] == pytest.approx(half[0], rel=1e-5)
    assert fitted["beta0"]["ci_high"] - fitted["beta0"]["value"] == pytest.approx(half[1], rel=1e-5)
    assert fitted["a"]["ci_low"] < A < fitted["a"]["ci_high"]
    # no profiles file: β₀, a are fitted all the same, the granular fits are not, and each case says why
    assert rec["global_cases"]["beta_scaling"] == [f"c{i}" for i in range(6)]
    assert "no case with θ > 0.22" in rec["global"]["phi_k"]["error"]
    assert all("left out of the fits across cases" in c["problems"][0] for c in rec["cases"])


def test_granular_laws_across_cases_recovered_with_theta_022_left_out(record):
    assert record["global_cases"]["granular"] == ["c1", "c2", "c3", "c4", "c5"]  # not c0 (θ = 0.22)
    for fit, names in (("phi_k", ("phi_c", "b")), ("mu_k", ("mu1", "mu2", "sqrt_k0"))):
        for name in names:
            assert record["global"][fit]["parameters"][name]["value"] == pytest.approx(GRANULAR[name], rel=1e-5)
    beta = record["global"]["beta_scaling"]["parameters"]
    assert beta["beta0"]["value"] == pytest.approx(BETA0, rel=1e-7)
    assert beta["a"]["value"] == pytest.approx(A, rel=1e-7)


def test_phi_m_mean_and_interval_over_cases(tmp_path):
    values = [0.61, 0.63, 0.62, 0.605, 0.64]
    outs = [outcome(f"c{i}", write_fits(tmp_path / f"c{i}_fits.json", *CASES[i + 1], tmp_path / "none.h5",
                                        1.0 + i, phi_m=v), tmp_path / "none.h5")
            for i, v in enumerate(values)]
    phi_m = results.build_record(outs)["phi_m"]
    mean = statistics.mean(values)
    half = stats.t.ppf(0.975, 4) * statistics.stdev(values) / math.sqrt(5)
    assert phi_m["parameters"]["phi_m"]["value"] == pytest.approx(mean, rel=1e-12)
    assert phi_m["parameters"]["phi_m"]["ci_high"] == pytest.approx(mean + half, rel=1e-12)
    assert (phi_m["min"], phi_m["max"], phi_m["n_cases"]) == (0.605, 0.64, 5)


def test_table_ii_scores_against_the_models_written_out(record, sweep_folder):
    """KD with the sweep's mean φ_m is the law the synthetic η_eq^m is drawn from: exact. Model
    F with the paper's parameters, by hand from Table II, pooled over the six cases."""
    paper, sweep = record["models"]["paper"], record["models"]["sweep"]
    assert sweep["parameters"]["phi_m"] == pytest.approx(PHI_M)
    kd = sweep["models"]["KD"]["all"]
    assert kd["rms_log10"] == pytest.approx(0.0, abs=1e-12) and kd["within"] == 1.0
    assert kd["case_spread"] == pytest.approx(0.0, abs=1e-12)
    log_ratio, moderate, means = [], [], []
    p = laws.PAPER
    for i, (re_p, theta) in enumerate(CASES):
        truth = SyntheticTruth(re_p=re_p, theta=theta, beta0=BETA0, a=A, phi_m=PHI_M,
                               **(OTHER_GRANULAR if theta <= 0.22 else GRANULAR))
        prof = synthetic_profiles(truth, NOISELESS, seed=i)
        v = prof.variables
        keep = ~v["static"] & ~v["near_wall"] & (v["phi"] >= 0.01) & (v["phi"] < p["phi_c"])
        phi, measured = v["phi"][keep], v["eta_eq_m"][keep]
        beta = 0.565 + 0.85 * x51(re_p, theta)
        phi_c, b, mu1, mu2, sk0 = 0.615, 0.7, 0.23, 0.75, 0.18
        mu = mu1 + (mu2 - mu1) * (phi_c - phi) / (phi_c - (1 - b * sk0) * phi)
        model = (1 - phi) ** -beta + mu * (1 + 0.635 * R * re_p) * (b * phi / (phi_c - phi)) ** 2
        ratio = np.log10(model / measured)
        log_ratio.append(ratio)
        moderate.append(ratio[measured <= 10])
        means.append(ratio.mean())
    pooled = np.concatenate(log_ratio)
    scores = paper["models"]["F"]
    assert scores["all"]["n_points"] == pooled.size
    assert scores["all"]["rms_log10"] == pytest.approx(np.sqrt(np.mean(pooled**2)), rel=1e-10)
    assert scores["all"]["within"] == pytest.approx(np.mean(np.abs(pooled) <= np.log10(2)))
    assert scores["all"]["case_spread"] == pytest.approx(np.std(means, ddof=1), rel=1e-10)
    assert scores["moderate"]["n_points"] == np.concatenate(moderate).size < pooled.size


def test_failed_and_unreadable_cases_are_reported_not_raised(sweep_folder, tmp_path):
    good = [outcome(f"c{i}", sweep_folder / f"c{i}_fits.json", sweep_folder / f"c{i}_profiles_hg1.h5")
            for i in (1, 2)]
    (tmp_path / "bad_fits.json").write_text("{not json")
    (tmp_path / "bad.h5").write_text("not a profiles file")
    broken_profiles = write_fits(tmp_path / "bp_fits.json", 10.0, 0.5, tmp_path / "bad.h5", 2.0)
    no_beta = write_fits(tmp_path / "nb_fits.json", 10.0, 0.67, tmp_path / "bad.h5", None)
    outs = good + [
        {"case": "lost", "state": "failed", "reason": "KilledWorker: all workers died"},
        outcome("corrupt", tmp_path / "bad_fits.json", tmp_path / "bad.h5"),
        outcome("vanished", tmp_path / "gone_fits.json", tmp_path / "gone.h5"),
        outcome("bad_profiles", broken_profiles, tmp_path / "bad.h5", tmp_path / "bad_fits.json"),
        outcome("no_beta", no_beta, tmp_path / "bad.h5"),
    ]
    rec = results.build_record(outs)
    cases = {c["case"]: c for c in rec["cases"]}
    assert cases["lost"]["state"] == "failed" and "fits" not in cases["lost"]
    assert "not a readable fits file" in cases["corrupt"]["problems"][0]
    assert "No such file" in cases["vanished"]["problems"][0]
    assert any("unreadable sittings file" in p for p in cases["bad_profiles"]["problems"])
    assert any("left out of the fits across cases" in p for p in cases["bad_profiles"]["problems"])
    assert cases["no_beta"]["fit_errors"] == ["beta: beta fit: no point in the window"]
    assert rec["global_cases"] == {"beta_scaling": ["c1", "c2", "bad_profiles"], "granular": ["c1", "c2"]}
    assert "parameters" in rec["global"]["phi_k"] and "error" in rec["global"]["beta_scaling"]
    assert rec["models"]["paper"]["cases"] == [str(sweep_folder / f"c{i}_profiles_hg1.h5") for i in (1, 2)]
    assert "not fitted" in rec["models"]["sweep"]["error"]  # (β₀, a) needs 4 cases
    text = results.markdown_section(rec)
    assert "failed: KilledWorker: all workers died" in text
    assert "- corrupt: " in text and "- vanished: " in text and "- no_beta: beta: " in text
    assert "done (files not read: see the last list)" in text
    few = results.build_record(outs[2:5])  # no case with fits left: nothing across cases
    assert few["global"] == {} and "fewer than two cases have fits" in results.markdown_section(few)


def test_docs_section_beside_the_paper_values(record):
    text = results.markdown_section(record, ["sweep/beta.png"])
    a = record["global"]["beta_scaling"]["parameters"]["a"]
    row = (f"| a | eq. (51) | {a['value']:.3g} [{a['ci_low']:.3g}, {a['ci_high']:.3g}] | 6 | "
           f"{published('a').value:g} | {published('a').source} |")
    assert row in text
    assert "| φ_m | eq. (30), mean of the cases | 0.6 [0.6, 0.6]; cases 0.6 to 0.6 | 6 | 0.622 ± 0.02 |" in text
    beta = BETA0 + A * x51(1.0, 0.67)
    # β of the reference case beside the paper's measured one and eq. (51) with the paper's β₀, a
    assert f"| c3 | {beta:.3g} [{beta - 0.1:.3g}, {beta + 0.1:.3g}] | 1.71 | 1.76 |" in text
    assert "### c3: the reference case beside the paper's values" in text
    assert "| KD | sweep | " in text and "| FLBC | paper | " in text
    assert "| c0 | 0.1 | 0.22 | 0.674 | done | 1300 | [550, 1300] | 2 | 1.5 |" in text
    assert "![beta](sweep/beta.png)" in text


def test_report_and_plot_commands(record, sweep_folder, tmp_path, monkeypatch, capsys):
    """``--report`` writes the section and the figures of the ``sweep`` family (two of its
    families here, for time; every family it names is registered)."""
    pytest.importorskip("matplotlib")
    import bedload.plots.sweep as sweep_plots
    import bedload.sweep.command as sweep_command
    from bedload.plots import all_families

    assert {f for f, _ in sweep_plots.SWEEP_FIGURES} <= set(all_families())
    monkeypatch.setattr(sweep_plots, "SWEEP_FIGURES", (("beta", "Fig. 8(b, c)"), ("phi-m", "Fig. 14(b)")))
    (tmp_path / "docs" / "sweep").mkdir(parents=True)
    (tmp_path / "docs" / "sweep" / "stale.png").write_bytes(b"")
    page = tmp_path / "docs" / "sweep.md"
    page.write_text(f"# Sweep\n\n{results.SECTION_BEGIN}\nold\n{results.SECTION_END}\n")
    monkeypatch.setattr(sweep_command, "repository_root", lambda: tmp_path)
    assert main(["sweep", "--report", "--runs", str(sweep_folder)]) == 0
    text = page.read_text()
    drawn = sorted(f.name for f in (tmp_path / "docs" / "sweep").glob("*.png"))
    assert drawn == ["beta.png", "phi_m.png"]
    assert all(f"](sweep/{name})" in text for name in drawn) and "old" not in text
    capsys.readouterr()
    assert main(["sweep", "--report", "--runs", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a readable sweep record" in err[0] and "run `bedload sweep` first" in err[0]
    old = tmp_path / "old" / "sweep.json"
    old.parent.mkdir()
    old.write_text(json.dumps({**record, "version": 1}))
    assert main(["sweep", "--report", "--runs", str(old.parent)]) == 2
    assert "run `bedload sweep` again" in capsys.readouterr().err
    assert main(["plot", "sweep", str(sweep_folder / "c1_fits.json"), "-o", str(tmp_path)]) == 2
    assert "not a bedload sweep record" in capsys.readouterr().err
    assert main(["plot", "beta", str(sweep_folder / "sweep.json"), "-o", str(tmp_path / "f")]) == 0
    assert (tmp_path / "f" / "beta.png").exists()


def test_a_failed_case_keeps_its_wall_time_from_its_sittings(tmp_path):
    """A failed case's outcome names no outputs; its sittings file, found by the case's name in
    the runs folder, still gives its wall time."""
    from bedload.sweep.results import case_entry

    sittings = [{"wall_s": 100.0}, {"wall_s": 20.0}]
    (tmp_path / "f_dx5.sittings.json").write_text(json.dumps(sittings))
    entry = case_entry({"case": "f_dx5", "state": "failed", "reason": "blew up"}, tmp_path)
    assert entry["wall_s"] == 120.0 and entry["sittings"] == 2 and entry["window"] is None
