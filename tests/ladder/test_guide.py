"""``bedload info``'s rule from the ladder (``bedload.ladder.guide``, ``bedload.info``): the shipped
summary against the committed records, the nearest case, and the lines on tiny configs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import ROOT

from bedload.cli import main
from bedload.config import load_config
from bedload.info import ladder_text
from bedload.ladder import guide
from bedload.scenes.bedload_couette import tiny_case


def test_the_shipped_summary_is_what_the_committed_records_give():
    """`bedload ladder --report` regenerates it with the page; a record changed without it fails
    here."""
    from bedload.ladder.records import read_record
    from bedload.ladder.report import record_paths

    docs = ROOT / "docs"
    records = [read_record(p) for p in record_paths(docs)]
    assert guide.load_summary() == json.loads(json.dumps(guide.build_summary(records, docs)))


def _point(re_p, theta, r=2.5, reference=True):
    return {"name": f"p{re_p}_{theta}", "title": "t", "Re_p": re_p, "theta": theta,
            "density_ratio": r, "reference": {"label": "x", "wall_s": 1.0} if reference else None,
            "rungs": []}


def test_near_is_within_each_factor_and_nearest_weighs_them_by_it():
    here = {"Re_p": 1.0, "theta": 0.5, "density_ratio": 2.5}
    assert guide.is_near(_point(2.0, 0.5), here) and guide.is_near(_point(1.0, 0.4), here)
    assert not guide.is_near(_point(2.01, 0.5), here)
    assert not guide.is_near(_point(1.0, 0.5, r=2.1), here)     # r 1.19 times, beyond 1.1
    # a factor 2 in Re_p counts as much as a factor 1.25 in θ
    assert guide.distance(_point(2.0, 0.5), here) == pytest.approx(1.0)
    assert guide.distance(_point(1.0, 0.5 * 1.25), here) == pytest.approx(1.0)
    points = [_point(4.0, 0.5), _point(1.0, 0.5 * 1.25**1.5), _point(1.0, 0.5, reference=False)]
    assert guide.nearest(points, here, measured=True) is points[1]
    assert guide.nearest(points, here, measured=False) is points[2]
    assert guide.nearest(points[2:], here, measured=True) is None


def _reference_errors() -> dict[str, float]:
    record = json.loads((ROOT / "docs" / "ladder" / "rep1_theta067.json").read_text())
    rungs = {e["key"]: e for e in record["rungs"]}
    q_ref = rungs[record["reference"]]["q"]
    return {e["label"]: e["errors"]["q"]["difference"] / q_ref for e in record["rungs"]
            if e.get("errors")}


def test_info_gives_each_rungs_error_at_the_reference_case(write_config, capsys):
    """The tiny case has the reference case's (Re_p, θ, r) in a smaller cell: the lines give each
    rung's signed error against the resolved run, read here from the case's record."""
    path = write_config(tiny_case())
    assert main(["info", str(path)]) == 0
    text = capsys.readouterr().out
    assert "nearest measured case: Reference case" in text
    assert "the same Re_p, θ and r" in text and "measured on the case's cell" in text
    for label, error in _reference_errors().items():
        percent = 100 * abs(error)
        share = f"{percent:.0f}" if percent >= 10 else f"{percent:.2g}"
        assert f"{label}: q {share} % {'above' if error > 0 else 'below'} the reference" in text


def test_info_says_when_no_measured_case_is_near(write_config):
    text = ladder_text(load_config(write_config(tiny_case(physics={"reynolds": 100.0}))))
    assert "no measured case is near" in text and "not known to hold here" in text
    assert "Re_p is 100 times the case's" in text


def test_info_near_an_experiment_names_it(write_config):
    text = ladder_text(load_config(write_config(tiny_case(
        physics={"reynolds": 0.05, "shields": 0.35, "density_ratio": 2.1}))))
    assert "nearest measured case: Aussillous et al. (2013), case A10" in text
    assert "q_v = ∫ u_p dy" in text and "the reference (measured)" in text


def test_info_without_a_summary(write_config, tmp_path: Path):
    text = ladder_text(load_config(write_config(tiny_case())), tmp_path / "none.json")
    assert "no summary shipped" in text
