"""The ladder's record, error and chart machinery (``bedload.ladder``) on synthetic profiles
whose errors are worked out by hand in each test (seconds; no run, no solver)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from bedload.cli import main
from bedload.errors import BedloadError
from bedload.ladder import metrics
from bedload.ladder.pipeline import rung1_config, rung_errors, sittings_wall, write_record
from bedload.ladder.records import RECORD_FORMAT, read_record


def test_profile_error_on_a_hand_made_profile():
    """Masked heights 1–4: differences 0.5, 0, −1, 0 → max 1, rms √(1.25/4); the band ±0.6
    holds three of the four; height 0 is masked out although its difference is 10."""
    ref = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    val = np.array([10.0, 1.5, 2.0, 2.0, 4.0])
    mask = np.array([False, True, True, True, True])
    out = metrics.profile_error(ref, val, mask, ref - 0.6, ref + 0.6)
    assert out["max_abs"] == pytest.approx(1.0)
    assert out["rms"] == pytest.approx(math.sqrt(1.25 / 4))
    assert out["inside_band"] == pytest.approx(0.75)
    assert out["band_half_width"] == pytest.approx(0.6)
    assert out["heights"] == 4 and out["compared"] == pytest.approx(1.0)


def test_profile_error_counts_heights_the_rung_does_not_have():
    """A rung without grains at one of four masked heights: compared = 3/4, and the errors are
    those of the three others (0.5, 0, −1 → max 1, rms √(1.25/3))."""
    ref = np.array([1.0, 2.0, 3.0, 4.0])
    val = np.array([1.5, 2.0, 2.0, np.nan])
    out = metrics.profile_error(ref, val, np.ones(4, dtype=bool))
    assert out["compared"] == pytest.approx(0.75)
    assert out["rms"] == pytest.approx(math.sqrt(1.25 / 3))
    assert out["inside_band"] is None


def test_scalar_error_against_the_reference_band():
    """1.1 against 1.0 ± 0.05: 10 % off, outside, a 5 % half width; 1.02 is inside."""
    out = metrics.scalar_error(1.1, 1.0, (0.95, 1.05))
    assert out["rel_error"] == pytest.approx(0.1)
    assert out["difference"] == pytest.approx(0.1)
    assert out["inside_band"] is False
    assert out["band_rel_half_width"] == pytest.approx(0.05)
    assert metrics.scalar_error(1.02, 1.0, (0.95, 1.05))["inside_band"] is True


def test_flux_barycentre_of_a_linear_flux_density():
    """φ u_p = y on [0, 1]: ∫y² dy / ∫y dy = 2/3; no flux: NaN."""
    y = np.linspace(0.0, 1.0, 2001)
    assert metrics.flux_barycentre(y, np.ones_like(y), y) == pytest.approx(2.0 / 3.0, abs=1e-6)
    assert math.isnan(metrics.flux_barycentre(y, np.zeros_like(y), y))


def test_surface_height_of_a_ramp():
    """φ falling linearly from 0.6 at y = 0 to 0 at y = 6: half of 0.6 at y = 3; the mask
    leaving out heights below y = 2 (largest φ 0.4) moves it to y = 4."""
    y = np.linspace(0.0, 10.0, 11)
    phi = np.clip(0.6 - 0.1 * y, 0.0, None)
    assert metrics.surface_height(y, phi) == pytest.approx(3.0)
    assert metrics.surface_height(y, phi, y >= 2.0) == pytest.approx(4.0)
    assert math.isnan(metrics.surface_height(y, np.zeros_like(y)))


def test_block_interval_of_two_blocks():
    """Ratios 1 and 3 of two blocks: the whole ratio 8/4 = 2, half width
    t(0.975, 1) · √2 / √2 = 12.706."""
    out = metrics.block_interval([1.0, 1.0, 3.0, 3.0], [1.0, 1.0, 1.0, 1.0])
    assert out["value"] == pytest.approx(2.0)
    assert out["high"] - out["value"] == pytest.approx(12.7062, rel=1e-4)
    assert out["blocks"] == 2.0


def test_on_heights_keeps_gaps_and_range():
    y = np.array([0.0, 1.0, 2.0, 3.0])
    out = metrics.on_heights([0.5, 1.5, 2.5, 4.0], y, [0.0, 1.0, np.nan, 3.0])
    assert out[0] == pytest.approx(0.5)
    assert np.isnan(out[1]) and np.isnan(out[2]) and np.isnan(out[3])


@pytest.mark.parametrize("call, message", [
    (lambda: metrics.profile_error(np.zeros(3), np.zeros(4), np.ones(3, bool)), "differ in shape"),
    (lambda: metrics.scalar_error(1.0, 0.0), "non-zero reference"),
    (lambda: metrics.scalar_error(1.0, 1.0, (2.0, 1.0)), "low <= high"),
    (lambda: metrics.block_interval([1.0, 2.0], [1.0, 1.0]), "at least 4 snapshots"),
    (lambda: metrics.on_heights([0.5], [1.0, 0.0], [0.0, 1.0]), "strictly increasing"),
])
def test_bad_input_is_one_clear_error(call, message):
    with pytest.raises(BedloadError, match=re.escape(message)):
        call()


def test_sittings_wall_of_a_segment_started_midway():
    """Sittings: initialisation (100 s), 0 → 750 (7500 s), 750 → 1300 (5500 s); up to t = 550:
    100 + 7500 · 550/750 = 5600 s; all: 13100 s."""
    sittings = [{"t_from": 0.0, "t_to": 0.0, "wall_s": 100.0},
                {"t_from": 0.0, "t_to": 750.0, "wall_s": 7500.0},
                {"t_from": 750.0, "t_to": 1300.0, "wall_s": 5500.0}]
    assert sittings_wall(sittings) == pytest.approx(13100.0)
    assert sittings_wall(sittings, until=550.0) == pytest.approx(5600.0)


def synthetic_record() -> dict:
    """A reference with bands and a rung whose errors are known: on heights 0…9 (0 and 9 near
    the walls) the rung's φ is the reference's + 0.1 at heights 1–4 and equal elsewhere, its
    u_p the reference's + 0.2 where the reference's φ ≥ 0.025 (heights 1–6), its u_f equal;
    q 0.75 against 1.0 ± 0.1, h_bed 5.5 against 5.0 ± 0.2, surface 4.25 against 4.0."""
    y = np.arange(10.0)
    near_wall = np.array([True] + [False] * 8 + [True])
    phi_ref = np.array([0.6, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1, 0.01, 0.0, 0.0])
    u_ref = np.linspace(0.0, 1.0, 10)
    uf_ref = np.linspace(0.0, 2.0, 10)
    phi = phi_ref.copy()
    phi[1:5] += 0.1
    u_p = u_ref + 0.2
    band = 0.05

    def lst(a):
        return [float(v) for v in a]

    reference = {"key": "dx5", "rung": "resolved", "label": "resolved, d/Δx = 5",
                 "q": 1.0, "q_band": [0.9, 1.1], "h_bed": 5.0, "h_bed_band": [4.8, 5.2],
                 "surface": 4.0,
                 "wall_s": 1e4, "window": [550.0, 1300.0], "samples": 150, "q/(V_s d)": 10.0,
                 "profiles": {"phi": lst(phi_ref), "phi_lo": lst(phi_ref - band),
                              "phi_hi": lst(phi_ref + band), "u_p": lst(u_ref),
                              "u_p_lo": lst(u_ref - band), "u_p_hi": lst(u_ref + band),
                              "u_f": lst(uf_ref), "u_f_lo": lst(uf_ref - band),
                              "u_f_hi": lst(uf_ref + band)}}
    rung = {"key": "rung0_paper", "rung": "0", "label": "rung 0, the paper's laws", "q": 0.75,
            "q_band": None, "h_bed": 5.5, "h_bed_band": None, "surface": 4.25, "wall_s": 0.01,
            "q/(V_s d)": 7.5,
            "wall_note": "the median of 5 solves",
            "profiles": {"phi": lst(phi), "u_p": lst(u_p), "u_f": lst(uf_ref)}}
    rung["errors"] = rung_errors(rung, reference, near_wall)
    return {"format": RECORD_FORMAT, "case": "synthetic", "title": "Synthetic case",
            "config": "configs/none.toml", "reference": "dx5", "reference_case": "synthetic_dx5",
            "V_s": 0.1, "hg": 1.0, "y": lst(y), "near_wall": [bool(v) for v in near_wall],
            "rungs": [rung, reference]}


def test_rung_errors_of_the_synthetic_record():
    """By hand (synthetic_record): q 25 % off, outside [0.9, 1.1]; h_bed +0.5 d, outside; φ on
    the 8 interior heights: four differ by 0.1 → max 0.1, rms √(4 · 0.01/8), half inside the
    ±0.05 band; u_p on heights 1–6 (φ_ref ≥ 0.025, interior): 0.2 everywhere, none inside;
    u_f: zero, all inside; the surface +0.25 d."""
    e = synthetic_record()["rungs"][0]["errors"]
    assert e["q"]["rel_error"] == pytest.approx(0.25) and e["q"]["inside_band"] is False
    assert e["h_bed"]["difference"] == pytest.approx(0.5) and e["h_bed"]["inside_band"] is False
    assert e["surface"]["difference"] == pytest.approx(0.25)
    assert e["phi"]["max_abs"] == pytest.approx(0.1)
    assert e["phi"]["rms"] == pytest.approx(math.sqrt(4 * 0.01 / 8))
    assert e["phi"]["inside_band"] == pytest.approx(0.5)
    assert e["u_p"]["heights"] == 6
    assert e["u_p"]["max_abs"] == pytest.approx(0.2) and e["u_p"]["inside_band"] == 0.0
    assert e["u_f"]["max_abs"] == pytest.approx(0.0) and e["u_f"]["inside_band"] == 1.0


def test_chart_points_carry_the_records_errors():
    from bedload.plots.ladder import chart_points

    points = {p["key"]: p for p in chart_points(synthetic_record())}
    assert points["rung0_paper"]["q"] == pytest.approx(0.25)
    assert points["rung0_paper"]["phi"] == pytest.approx(math.sqrt(0.005))
    assert points["rung0_paper"]["u_p"] == pytest.approx(0.2)
    assert points["dx5"]["reference"] and points["dx5"]["q"] is None


def test_report_and_chart_from_a_record(tmp_path: Path):
    """The page and both figures come from the record alone; the page shows the record's
    numbers (0.25 and 0.5 of the errors above, the reference's q interval)."""
    from bedload.ladder.report import write_report

    write_record(synthetic_record(), tmp_path)
    page = write_report(tmp_path).read_text()
    assert (tmp_path / "ladder" / "ladder.png").stat().st_size > 0
    assert (tmp_path / "ladder" / "synthetic_profiles.png").stat().st_size > 0
    row = next(line for line in page.splitlines()
               if line.startswith("| rung 0, the paper's laws | 0.25 |"))
    assert "| no | 0.5 | 0.25 | 0.1 |" in row
    assert "[0.9, 1.1]" in page


def test_read_record_refuses_another_file(tmp_path: Path):
    path = tmp_path / "x.json"
    path.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(BedloadError, match="not a ladder record"):
        read_record(path)


def test_every_cases_rung1_config_is_an_unresolved_config(tmp_path: Path):
    """Each case's Table I config with its kind switched (decision 55) loads as a rung-1
    config, the resolved scene's sections included, with the column of L_y · cells_per_d cells."""
    from bedload.ladder.cases import CASES

    for case in CASES.values():
        config = rung1_config(case, tmp_path)
        assert config["scene"]["kind"] == "bedload_unresolved", case.name
        cells = config["geometry"]["box"][1] * config["grid"]["cells_per_d"]
        assert config.derived["cells_y"] == round(cells), case.name


def test_cli_refuses_report_with_a_case(capsys):
    assert main(["ladder", "--report", "rep1_theta067"]) == 2
    assert "give no CASE" in capsys.readouterr().err


def test_cli_refuses_an_unknown_case(capsys):
    assert main(["ladder", "nosuch"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown ladder case 'nosuch'" in err[0]




def test_a_resolved_entry_without_its_profiles_file_is_carried_from_the_record(tmp_path: Path):
    """The synthetic record's reference, its profiles file absent: the entry comes back as the
    record holds it, without its errors, saying where it came from; with no record, the one-line
    error of the missing file."""
    from bedload.ladder.pipeline import resolved_entry

    record = synthetic_record()
    record["generated"] = "2026-12-21 08:00:00"
    record["rungs"][1]["errors"] = {"q": {}}
    summary = {"resolution": 5}
    entry, ds = resolved_entry("synthetic_dx5", summary, tmp_path / "runs", tmp_path, record)
    assert ds is None and "errors" not in entry
    assert entry["profiles"] == record["rungs"][1]["profiles"] and entry["q"] == 1.0
    assert "docs/ladder/synthetic.json of 2026-12-21 08:00:00" in entry["carried_from"]
    record["rungs"][1]["carried_from"] = "docs/ladder/synthetic.json of 2026-12-20 10:00:00 (...)"
    again, _ = resolved_entry("synthetic_dx5", summary, tmp_path / "runs", tmp_path, record)
    assert again["carried_from"].startswith("docs/ladder/synthetic.json of 2026-12-20 10:00:00")
    with pytest.raises(BedloadError, match="no profiles file of the resolved run synthetic_dx5"):
        resolved_entry("synthetic_dx5", summary, tmp_path / "runs", tmp_path, None)
