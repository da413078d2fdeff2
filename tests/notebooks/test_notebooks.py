"""Execute every notebook of notebooks/ in quick mode and check the results it leaves behind.

No Jupyter kernel: the code cells of the nbformat-4 JSON are executed in order in one fresh
namespace, in a temporary working directory, with matplotlib's Agg backend,
BEDLOAD_NOTEBOOK_QUICK=1 and BEDLOAD_ROOT pointing at this checkout (the notebooks find
configs/ through it). Each notebook must have an entry in CHECKS that tests the numbers it
computes; a notebook that needs a module not merged yet is skipped, with the module named,
only while that module cannot be found. Each notebook has its jupytext text form beside it
(``<name>.py``, py:percent; pyproject.toml ``[tool.jupytext]``) with the same cells.
"""

from __future__ import annotations

import importlib.util
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jupytext
import matplotlib
import numba
import numpy as np
import pytest
from scipy import stats

from conftest import ROOT
from bedload.rheology import laws

NOTEBOOKS = ROOT / "notebooks"
PATHS = sorted(NOTEBOOKS.glob("*.ipynb"))
QUICK_SWITCH = 'QUICK = os.environ.get("BEDLOAD_NOTEBOOK_QUICK", "0") == "1"'

#: modules a notebook needs beyond those every checkout has
REQUIRES = {
    "03_fluid_verification": ("bedload.fluid",),
    "04_coupled_bedload": ("bedload.coupling", "bedload.ibm"),
}


def code_cells(path: Path) -> list[str]:
    notebook = json.loads(path.read_text())
    assert notebook["nbformat"] == 4, f"{path.name}: not an nbformat-4 notebook"
    return ["".join(c["source"]) for c in notebook["cells"] if c["cell_type"] == "code"]


def execute(path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    """Run the code cells of ``path`` in order in one namespace; return the namespace."""
    for module in REQUIRES.get(path.stem, ()):
        # skip only while the module is absent; a module that exists but fails to import fails
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"{path.name} needs {module}, not merged into this checkout")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.setenv("BEDLOAD_NOTEBOOK_QUICK", "1")
    monkeypatch.setenv("BEDLOAD_ROOT", str(ROOT))
    monkeypatch.chdir(tmp_path)
    threads = numba.get_num_threads()  # scenes and notebooks may set it; later tests must not see that
    namespace: dict[str, Any] = {"__name__": "__main__"}
    try:
        for index, source in enumerate(code_cells(path)):
            exec(compile(source, f"{path.name}, code cell {index}", "exec"), namespace)
    finally:
        plt.close("all")
        numba.set_num_threads(threads)
    assert namespace["QUICK"] is True
    return namespace


# --- what each notebook must have computed ---------------------------------------------------


def check_dry_bed(ns: dict[str, Any]) -> None:
    assert ns["profiles"].attrs["samples"] == 1
    assert 0.55 <= ns["phi_bulk"] <= 0.65  # between random loose and random close packing
    assert ns["pressure_positive"]
    # eq. (46) in the bulk of a dry static bed: the bound of tests/upscaling/test_upscale_dem_bed.py
    assert ns["balance_error"] <= 0.03


def check_rheology(ns: dict[str, Any]) -> None:
    # eq. (51) against the per-case fits the paper publishes (Sec. IV B 1), to half the gap
    # between the a = 0.85 and a = 1 lines of Fig. 8(c) (as validation case rheology_beta_scaling)
    for row in ns["beta_table"]:
        assert row["forms_spread"] <= 1e-12, row  # the three forms of eq. (51) agree
        half_gap = 0.5 * (1.0 - 0.85) * float(laws.beta_scaling_variable(row["Re_p"], row["theta"]))
        assert abs(row["eq51"] - row["paper_fit"]) <= half_gap, row
    assert ns["eta_f_at_0_3"] == pytest.approx(1.84, abs=0.005)  # Appendix B, (1 - 0.3)^-1.71
    # the fit on synthetic profiles recovers the truth inside its 95 % interval
    beta = ns["beta_fit"]["beta"]
    assert beta.ci_low <= ns["truth"].beta_value <= beta.ci_high
    low, high = stats.binom.interval(0.99, ns["n_draws"], 0.95)
    assert low / ns["n_draws"] <= ns["coverage"]["beta"] <= high / ns["n_draws"]
    assert ns["coverage_independent"]["beta"] < low / ns["n_draws"]  # why the correlation matters


def check_fluid(ns: dict[str, Any]) -> None:
    assert ns["tg_records"] and all(r.passed for r in ns["tg_records"])
    errors = np.asarray(ns["sweep_errors"])
    assert np.all(np.diff(errors) < 0)
    assert all(1.8 <= p <= 2.2 for p in ns["sweep_orders"])  # second order in space


def check_coupled(ns: dict[str, Any]) -> None:
    profiles = ns["profiles"]
    assert profiles.attrs["has_fluid"] == 1 and profiles.attrs["samples"] >= 2
    assert np.max(ns["series"]["max_divergence"]) < 1e-10  # the projection is exact
    assert ns["q_mean"] > 0  # the lid drags the grains downstream
    assert 0.5 <= ns["phi_max"] <= 0.66  # a packed bed under the flow


CHECKS: dict[str, Callable[[dict[str, Any]], None]] = {
    "01_dry_bed_to_profiles": check_dry_bed,
    "02_rheology_laws": check_rheology,
    "03_fluid_verification": check_fluid,
    "04_coupled_bedload": check_coupled,
}


def test_there_are_notebooks() -> None:
    assert PATHS, f"no notebooks in {NOTEBOOKS}"


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_notebook_is_clean(path: Path) -> None:
    """Outputs stripped, the quick switch present, no IPython-only syntax, a check registered."""
    notebook = json.loads(path.read_text())
    for cell in notebook["cells"]:
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and cell["execution_count"] is None, \
                f"{path.name}: stored outputs (strip them)"
            for line in "".join(cell["source"]).splitlines():
                assert not line.lstrip().startswith(("%", "!")), f"{path.name}: IPython magic {line!r}"
    assert any(QUICK_SWITCH in source for source in code_cells(path)), f"{path.name}: no QUICK switch"
    assert path.stem in CHECKS, f"{path.name}: add its result checks to CHECKS"


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_notebook_runs_quick(path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    namespace = execute(path, tmp_path, monkeypatch)
    CHECKS[path.stem](namespace)


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_notebook_and_its_text_form_have_the_same_cells(path: Path) -> None:
    text = path.with_suffix(".py")
    assert text.exists(), f"{text.name} missing: run `jupytext --sync notebooks/{path.name}`"
    cells = [(c.cell_type, c.source) for c in jupytext.read(path).cells]
    assert [(c.cell_type, c.source) for c in jupytext.read(text).cells] == cells, \
        f"{path.name} and {text.name} differ: run `jupytext --sync` on the one edited last"


def test_every_text_form_has_its_notebook() -> None:
    orphans = [p.name for p in NOTEBOOKS.glob("*.py") if not p.with_suffix(".ipynb").exists()]
    assert not orphans, f"text forms without a notebook: {orphans}"
