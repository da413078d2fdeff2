"""``bedload reproduce``: the chain run → upscale → fit → records on the quick form, resuming
and skipping what is done, and the page built from records and summaries."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bedload.cli import main
from bedload.reproduction.cases import CASES
from bedload.reproduction.pipeline import flux_plateau
from bedload.reproduction.report import write_report
from bedload.validation import compare, write_records

CASE = CASES["rep1_theta067_dx5"]


def test_quick_chain_runs_once_and_a_second_call_does_not_run_again(tmp_path, capsys):
    assert main(["reproduce", "--quick", "--runs", str(tmp_path)]) == 0
    first = capsys.readouterr()
    assert "(quick): 2 passed, 0 failed" in first.out
    assert "dry settling:" in first.err and "upscaled at h_g = 0.5 d" in first.err
    sittings = json.loads((tmp_path / "rep1_theta067_dx5_quick.sittings.json").read_text())
    assert len(sittings) == 1 and sittings[0]["initialisation_included"]
    assert sittings[0]["t_to"] == pytest.approx(6.0) and sittings[0]["wall_s"] > 0
    assert main(["reproduce", "--quick", "--runs", str(tmp_path)]) == 0
    second = capsys.readouterr()
    assert "not run again" in second.err and "dry settling" not in second.err
    assert len(json.loads((tmp_path / "rep1_theta067_dx5_quick.sittings.json").read_text())) == 1


def test_no_run_without_a_run_file_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["reproduce", "--quick", "--no-run", "--runs", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("bedload: error:") and "no run file" in err[-1]


def test_flux_plateau_of_a_noisy_constant_covers_it_and_starts_after_the_transient():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 400.0, 4001)
    q = 2.0 + 0.1 * rng.standard_normal(t.size) + np.where(t < 50.0, -2.0 + t / 25.0, 0.0)
    out = flux_plateau(t, q, (100.0, 400.0))
    assert out["q_ci_low"] < 2.0 < out["q_ci_high"]
    assert out["q_ci_high"] - out["q_ci_low"] < 0.02
    assert 20.0 < out["plateau_start"] < 120.0


def test_page_shows_each_record_beside_the_paper(tmp_path):
    """The page is built from the records and the summary alone."""
    docs = tmp_path / "docs"
    records = [compare(CASE.validation_name, "beta", "absolute", 1.9, 1.71, 0.15, "paper",
                       resolution=5)]
    write_records(CASE.validation_name, [r.__class__(**{**r.to_json(), "form": "full"})
                                         for r in records], docs / "validation" / "records")
    measured = {"samples": 10, "beta": 1.9, "beta ci": [1.8, 2.0], "q_mean/(V_s d)": 3.0,
                "q_mean": 0.25, "q_ci_low": 0.24, "q_ci_high": 0.26, "plateau_start": 300.0,
                "q_lag1_autocorrelation": 0.1, "h_bed": 9.0,
                "drag / Richardson-Zaki (median over the moving layer)": 1.1,
                "max granular velocity by h_g": {"1": 0.4}}
    summary = {"case": CASE.name, "config": CASE.config, "window": [550.0, 700.0],
               "protocol_window": [550.0, 1300.0], "t_end": 1300.0, "t_reached": 700.0,
               "sittings": [{"started": "2026-12-20 17:38:00", "initialisation_included": True,
                             "t_from": 0.0, "t_to": 700.0, "wall_s": 7000.0},
                            {"started": "2026-12-21 08:00:00", "initialisation_included": False,
                             "t_from": 700.0, "t_to": 800.0, "wall_s": 2000.0}],
               "config_changes": [{"key": "run.dt_max", "old": 1.0, "new": 0.00125, "time": 650.0}],
               "measured": measured,
               "paper_values": [{"quantity": "beta", "value": 1.71, "source": "paper"},
                                {"quantity": "phi_m", "value": 0.622, "source": "paper"}]}
    (docs / "reproduction").mkdir(parents=True)
    (docs / "reproduction" / f"{CASE.name}.json").write_text(json.dumps(summary))
    page = write_report(docs).read_text()
    assert "run reached t = 700/Γ̇ of 1300" in page and "[550, 700]/Γ̇ with 10 snapshots" in page
    assert "| beta | 1.9 | [1.8, 2] | 1.71 | absolute 0.15 | **outside** |" in page
    assert "| phi_m | n/a |" in page
    assert "| 2026-12-20 17:38:00 | yes | 0 | 700 | 116.7 | 10 |" in page
    assert "| 650 | run.dt_max | 1 | 0.00125 |" in page
    # the protocol's cost from the sittings without the initialisation: 20 s per 1/Γ̇
    assert "20 s of wall time per 1/Γ̇, the paper's 1300/Γ̇ at this resolution would take 7.22 h" in page


def test_a_reading_is_shown_only_for_a_value_outside_its_band(tmp_path, monkeypatch):
    """The case's reading of a banded quantity explains it while the value is outside."""
    import dataclasses

    import bedload.reproduction.report as report

    docs = tmp_path / "docs"
    reading = dataclasses.replace(CASE, readings={"beta": "READING OF BETA", "mu1": "READING OF MU1"})
    monkeypatch.setitem(report.CASES, CASE.name, reading)
    records = [compare(CASE.validation_name, "beta", "absolute", 1.9, 1.71, 0.15, "paper", resolution=5),
               compare(CASE.validation_name, "mu1", "absolute", 0.24, 0.23, 0.05, "paper", resolution=5)]
    write_records(CASE.validation_name, [r.__class__(**{**r.to_json(), "form": "full"})
                                         for r in records], docs / "validation" / "records")
    measured = {"samples": 10, "q_mean/(V_s d)": 3.0, "q_mean": 0.25, "q_ci_low": 0.24,
                "q_ci_high": 0.26, "plateau_start": 300.0, "q_lag1_autocorrelation": 0.1,
                "h_bed": 9.0, "drag / Richardson-Zaki (median over the moving layer)": 1.1,
                "max granular velocity by h_g": {"1": 0.4}}
    summary = {"case": CASE.name, "config": CASE.config, "window": [550.0, 1300.0],
               "protocol_window": [550.0, 1300.0], "t_end": 1300.0, "t_reached": 1300.0,
               "measured": measured, "paper_values": []}
    (docs / "reproduction").mkdir(parents=True)
    (docs / "reproduction" / f"{CASE.name}.json").write_text(json.dumps(summary))
    page = write_report(docs).read_text()
    assert "- **beta**: READING OF BETA" in page
    assert "READING OF MU1" not in page


def test_two_estimates_agree_within_their_combined_spread_and_differ_beyond_it():
    from bedload.reproduction.report import consistent

    # σ = 0.1/1.96 each: the combined 95 % spread is 0.1 √2 ≈ 0.1414
    assert consistent(1.0, (0.9, 1.1), 1.14, (1.04, 1.24))
    assert not consistent(1.0, (0.9, 1.1), 1.15, (1.05, 1.25))
    assert consistent(1.0, (0.9, 1.1), 1.0, (1.0, 1.0))


def test_a_repeated_case_is_compared_beside_the_case_it_repeats(tmp_path):
    """A case with ``beside`` shows its run next to the other's, quantity by quantity."""
    fast = CASES["rep1_theta067_dx5_fast"]
    assert fast.beside == CASE.name
    docs = tmp_path / "docs"
    (docs / "reproduction").mkdir(parents=True)
    for case, beta, q, rate in ((CASE, 1.80, 0.150, 12.0), (fast, 2.10, 0.152, 5.0)):
        measured = {"samples": 10, "beta": beta, "beta ci": [beta - 0.1, beta + 0.1],
                    "q_mean/(V_s d)": 3.0, "q_mean": q, "q_ci_low": q - 0.01, "q_ci_high": q + 0.01,
                    "plateau_start": 0.0, "q_lag1_autocorrelation": 0.1, "h_bed": 9.0,
                    "drag / Richardson-Zaki (median over the moving layer)": 1.1,
                    "max granular velocity by h_g": {"1": 0.4}}
        summary = {"case": case.name, "config": case.config, "window": [550.0, 1300.0],
                   "protocol_window": [550.0, 1300.0], "t_end": 1300.0, "t_reached": 1300.0,
                   "sittings": [{"started": "2026-12-21 15:00:00", "initialisation_included": False,
                                 "t_from": 0.0, "t_to": 100.0, "wall_s": 100.0 * rate}],
                   "measured": measured, "paper_values": []}
        (docs / "reproduction" / f"{case.name}.json").write_text(json.dumps(summary))
    page = write_report(docs).read_text()
    section = page[page.index("### Beside `rep1_theta067_dx5`"):]
    assert "| q_mean | 0.152 | [0.142, 0.162] | 0.15 | [0.14, 0.16] | agree |" in section
    assert "| beta | 2.1 | [2, 2.2] | 1.8 | [1.7, 1.9] | **differ** |" in section
    assert "5 s here, 12 s there (2.4 times this run's" in section
    assert page.count("### Beside") == 1  # the case it repeats has no such section
