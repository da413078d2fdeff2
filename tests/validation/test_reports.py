"""Generated reports from synthetic record and benchmark files in a temporary folder."""

from __future__ import annotations

import json

from bedload.bench.report import write_report as write_performance
from bedload.validation import compare, write_records
from bedload.validation.report import write_report as write_validation

PNG = b"\x89PNG\r\n\x1a\n"


def synthetic_records(directory):
    conv = [
        compare("poiseuille", "u_max", "relative", 1.0 + err, 1.0, 0.05, "closed form",
                resolution=n, wall_s=wall)
        for n, err, wall in ((8, 0.04, 0.5), (16, 0.01, 2.0), (32, 0.0025, 9.0))
    ]
    conv.append(compare("poiseuille", "order", "order", 1.98, 2.0, 0.2, "theory"))
    drag = [compare("settling", "drag", "relative", 1.3, 1.0, 0.1, "Stokes 1851",
                    resolution="d/dx=10", wall_s=3.0)]
    stab = [
        compare("stability_ibm", "stable", "range", float(ok), [1, 1], None, "blow-up check",
                parameters={"density_ratio": r, "cfl": c})
        for r, c, ok in ((0.3, 0.5, 0), (1.5, 0.5, 1), (2.5, 0.9, 1))
    ]
    write_records("poiseuille", conv, directory)
    write_records("settling", drag, directory)
    write_records("stability_ibm", stab, directory)


def test_validation_report(tmp_path):
    records = tmp_path / "records"
    synthetic_records(records)
    written = write_validation(records, tmp_path / "docs", cases={})
    names = sorted(p.name for p in written)
    assert names == ["speed_accuracy.png", "stability.md", "stability_map.png", "validation.md"]
    text = (tmp_path / "docs" / "validation.md").read_text()
    assert "**8 records in 3 cases: 6 passed, 2 failed** (failing cases: settling, stability_ibm)" in text
    assert "## poiseuille" in text and "## settling" in text
    assert "| drag | relative | 1.3 | 1 | Stokes 1851 | 0.3 | 0.1 | **FAIL** | d/dx=10 | 3 | full |" in text
    stability = (tmp_path / "docs" / "stability.md").read_text()
    assert ("| density_ratio | cfl | quantity | value | result | guard agrees | resolution |"
            in stability)
    assert "| 0.3 | 0.5 | stable | 0 | **unstable** | **no** | - |" in stability
    assert "3 runs: 2 stable, 1 unstable; the code's guard predicted 2 of 3" in stability
    for png in ("speed_accuracy.png", "stability_map.png"):
        assert (tmp_path / "docs" / "validation" / png).read_bytes().startswith(PNG)


def test_validation_report_without_records(tmp_path):
    written = write_validation(tmp_path / "records", tmp_path / "docs", cases={})
    assert "0 records in 0 cases" in (tmp_path / "docs" / "validation.md").read_text()
    assert "No stability records yet." in (tmp_path / "docs" / "stability.md").read_text()
    assert all(p.exists() for p in written)


def test_performance_report(tmp_path):
    results = tmp_path / "results"
    results.mkdir()
    doc = {
        "machine": {"cpu": "Test CPU", "cores": 2},
        "scenes": [
            {"scene": "fluid", "label": "40x200x40", "cells": 320000, "threads": 1,
             "ms_per_step": 12.5, "ns_per_cell_step": 39.06, "breakdown": {"poisson": 0.4}},
            {"scene": "fluid", "label": "20x100x20", "cells": 40000, "threads": 2,
             "ms_per_step": 1.75},
        ],
    }
    (results / "fluid.json").write_text(json.dumps(doc))
    out = write_performance(results, tmp_path / "docs" / "performance.md")
    text = out.read_text()
    assert "## fluid" in text
    assert "Machine: cpu Test CPU, cores 2." in text
    assert ("| scene | label | cells | threads | ms_per_step | ns_per_cell_step | "
            "breakdown.poisson |") in text
    assert "| fluid | 40x200x40 | 320000 | 1 | 12.5 | 39.06 | 0.4 |" in text
    assert "| fluid | 20x100x20 | 40000 | 2 | 1.75 | - | - |" in text
    empty = write_performance(tmp_path / "none", tmp_path / "p.md")
    assert "No benchmark results yet." in empty.read_text()


def test_stability_map_draws_scheme_cases_as_grids_and_number_cases_as_maps():
    """A case varying a scheme is placed by Δt (x) and scheme (rows); a per-scheme column map,
    whose scheme is one value, by its two numbers; the run's results are not axes."""
    from bedload.validation.report import _categorical_axes

    kicked = [compare("stability_kicked", "stable", "range", 1.0, [1, 1], None, "criterion",
                      parameters={"dt": dt, "scheme": s, "decay": 0.1, "problem": ""})
              for s in ("a", "b") for dt in (0.01, 0.005)]
    assert _categorical_axes(kicked) == ("dt", ["scheme"])
    beds = [compare("stability_viscous", "stable", "range", 1.0, [1, 1], None, "criterion",
                    parameters={"bed": b, "viscous": v, "dt": 0.01, "scheme": "one", "steps": 3})
            for b in ("kicked", "released") for v in ("y", "factored")]
    assert _categorical_axes(beds) == ("dt", ["bed", "viscous"])
    column = [compare("stability_scheme_map", "stable", "range", 1.0, [1, 1], None, "criterion",
                      parameters={"density_ratio": r, "cfl": 0.5, "scheme": "paper", "refused": False})
              for r in (0.5, 2.5)]
    assert _categorical_axes(column) is None
