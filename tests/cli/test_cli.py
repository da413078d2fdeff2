"""The ``bedload`` command: help, exit codes, one-line errors, ``info`` numbers."""

from __future__ import annotations

import math
import re
import subprocess
import sys

import pytest
from conftest import BEDLOAD_MINIMAL, ROOT, write_run

from bedload.cli import main

SUBCOMMANDS = ["run", "upscale", "fit", "plot", "reproduce", "ladder", "sweep", "validate", "bench",
               "info", "close"]


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_every_subcommand_has_help(command, capsys):
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0
    assert "usage: bedload" in capsys.readouterr().out


def test_console_entry_point_runs():
    env = {"PYTHONPATH": str(ROOT / "src")}
    out = subprocess.run([sys.executable, "-m", "bedload", "--help"], capture_output=True,
                         text=True, env=env, timeout=120)
    assert out.returncode == 0
    for command in SUBCOMMANDS:
        assert command in out.stdout


def one_line_error(argv, capsys, code=2) -> str:
    assert main(argv) == code
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    return lines[0]


def test_typo_in_a_key_exits_2_naming_the_key(write_config, capsys):
    path = write_config(BEDLOAD_MINIMAL + "[particles]\ncuont = 170\n")
    line = one_line_error(["info", str(path)], capsys)
    assert "particles.cuont" in line and "count" in line


def test_non_physical_value_exits_2(write_config, capsys):
    path = write_config(BEDLOAD_MINIMAL + "[physics]\ndensity_ratio = -1.0\n")
    line = one_line_error(["info", str(path)], capsys)
    assert "physics.density_ratio = -1.0" in line


def test_missing_file_exits_2(tmp_path, capsys):
    assert "no such" in one_line_error(["info", str(tmp_path / "absent.toml")], capsys)
    assert "no such" in one_line_error(["run", str(tmp_path / "absent.toml")], capsys)


def test_bad_run_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    assert "bad.h5" in one_line_error(["info", str(bad)], capsys)


def test_run_refuses_a_configuration_measured_unstable(tmp_path, capsys):
    # docs/stability.md: CFL targets above 1 blow up the coupling; the run must refuse at once.
    text = (ROOT / "configs" / "demo.toml").read_text().replace("[run]\n", "[run]\ncfl = 1.2\n", 1)
    config = tmp_path / "unstable.toml"
    config.write_text(text)
    line = one_line_error(["run", str(config)], capsys)
    assert "run.cfl = 1.2" in line and "unstable" in line


def derived_value(out: str, symbol: str) -> float:
    match = re.search(rf"^\s*{re.escape(symbol)}\s*=\s*(\S+)", out, re.MULTILINE)
    assert match, f"{symbol} not printed"
    return float(match[1])


def test_info_prints_the_reference_numbers(capsys):
    assert main(["info", str(ROOT / "configs" / "rep1_theta067.toml")]) == 0
    out = capsys.readouterr().out
    assert "bedload_couette" in out
    # Sec. II C / Fig. 2 / Table I: Re_p = 1, θ = 0.67, r = 2.5, Ga ≈ 1.22, St = 2.5, V_s/(Γ̇d) = 1/(18θ)
    assert derived_value(out, "Re_p") == 1
    assert derived_value(out, "θ") == 0.67
    assert derived_value(out, "r") == 2.5
    assert derived_value(out, "Ga") == pytest.approx(1.22, abs=0.005)
    assert derived_value(out, "St") == 2.5
    assert derived_value(out, "V_s/(Γ̇d)") == pytest.approx(0.083, abs=0.0005)
    assert derived_value(out, "U_top/(Γ̇d)") == 10
    assert derived_value(out, "Γ̇ Δt_DEM") == pytest.approx(1e-3 * math.sqrt(1.5 * 0.67) / 50,
                                                            rel=1e-3)
    assert "wall time" in out


def test_info_estimates_the_wall_time_from_the_entry_of_the_runs_scheme(tmp_path):
    from bedload.config import load_config
    from bedload.info import load_benchmarks, wall_time_text
    from bedload.scenes.bedload_couette import estimate_wall_s

    cfg = load_config(ROOT / "configs" / "demo.toml").replace(run={"t_end": 100.0})
    assert "no benchmark yet" in wall_time_text(cfg, tmp_path)
    entry = ('{{"scene": "coupled", "label": "{label}", "cells": 10000, "ms_per_step": {ms}, '
             '"dem_steps_per_fluid_step": 100.0, "breakdown": {{"dem": 0.0}}, "threads": 2, '
             '"forcing_subloops": {loops}, "subloop_projection": {projection}, '
             '"markers_every_substep": true}}')
    (tmp_path / "coupled.json").write_text(
        '{"machine": {}, "scenes": ['
        + entry.format(label="paper", ms=30.0, loops=2, projection="false") + ", "
        + entry.format(label="small", ms=3.0, loops=3, projection="true") + "]}")
    benchmarks = load_benchmarks(tmp_path)
    demo = estimate_wall_s(cfg, benchmarks)[0]
    paper = estimate_wall_s(cfg.replace(ibm={"forcing_subloops": 2, "subloop_projection": False}),
                            benchmarks)[0]
    assert paper == pytest.approx(10.0 * demo)  # each config reads its own scheme's entry
    assert "wall time: about" in wall_time_text(cfg, tmp_path)
    # twice the cells of the entry: the fluid and IBM time per step doubles
    assert estimate_wall_s(cfg, {"coupled": {"scenes": [
        {**benchmarks["coupled"]["scenes"][1], "cells": 20000}]}})[0] == pytest.approx(demo / 2)


def test_info_reads_the_lubricated_entry_and_falls_back_to_the_unlubricated_one():
    """A lubricated run reads the entry measured with lubrication; where there is none, the
    same scheme's entry without it, and the estimate says so."""
    from bedload.config import load_config
    from bedload.scenes.bedload_couette import estimate_wall_s

    cfg = load_config(ROOT / "configs" / "demo.toml").replace(dem={"lubrication": True})
    entry = {"scene": "coupled", "cells": 10000, "dem_steps_per_fluid_step": 100.0,
             "breakdown": {"dem": 0.0}, "threads": 2, "forcing_subloops": 3,
             "subloop_projection": True, "markers_every_substep": True}
    plain = {**entry, "label": "plain", "ms_per_step": 3.0}
    lubricated = {**entry, "label": "lubricated", "ms_per_step": 6.0, "lubrication": True}
    both = estimate_wall_s(cfg, {"coupled": {"scenes": [plain, lubricated]}})
    alone = estimate_wall_s(cfg, {"coupled": {"scenes": [plain]}})
    assert both[0] == pytest.approx(2.0 * alone[0])
    assert "without lubrication" in alone[1] and "without lubrication" not in both[1]
    unlubricated = estimate_wall_s(cfg.replace(dem={"lubrication": False}),
                                   {"coupled": {"scenes": [lubricated]}})
    assert unlubricated is None  # a lubricated entry does not stand for a run without it


def test_info_summarises_a_run_file(tmp_path, capsys):
    path = tmp_path / "run.h5"
    write_run(path, snapshots=3)
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "snapshots: 3 (t = 0 .. 0.5)" in out
    assert "particles/position (6, 3)" in out
    assert "series: 9 rows" in out


def test_info_lists_kinds(capsys):
    assert main(["info", "--kinds"]) == 0
    assert "bedload_couette" in capsys.readouterr().out


def test_validate_list_and_bench_unknown(capsys):
    from bedload.validation import all_cases

    assert main(["validate", "--list"]) == 0
    assert capsys.readouterr().out.split() == list(all_cases())
    assert "unknown" in one_line_error(["bench", "no_such_scene"], capsys)
    assert "unknown" in one_line_error(["validate", "no_such_case"], capsys)


def test_openmp_threads_wait_passively_unless_the_user_chose(tmp_path):
    """Importing bedload makes numba's OpenMP threads wait passively (a busy machine then
    costs about what one thread costs, docs/decisions.md); a user's own choice is kept."""
    import os
    import subprocess
    import sys

    code = "import os, bedload; print(os.environ['OMP_WAIT_POLICY'])"
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "PASSIVE"
    env["OMP_WAIT_POLICY"] = "ACTIVE"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "ACTIVE"


def test_wall_time_estimate_counts_the_whole_run_at_the_scenes_time_step():
    """At d/Δx = 5 the lid's CFL sets Δt = 0.5 · 0.2 d / (10 Γ̇d) = 0.01/Γ̇; an entry of the same
    cells and scheme costing 100 ms per step with 20 ms of it DEM (500 DEM steps) gives
    (t_end + 200/Γ̇ of fixed-bed flow) / Δt steps of 80 ms plus 0.04 ms per DEM step."""
    from bedload import load_config
    from bedload.scenes.bedload_couette import estimate_wall_s

    config = load_config(ROOT / "configs" / "reproduction" / "rep1_theta067_dx5.toml")
    entry = {"cells": 40000, "ms_per_step": 100.0, "dem_steps_per_fluid_step": 500.0,
             "breakdown": {"dem": 20.0}, "forcing_subloops": 3, "subloop_projection": True,
             "markers_every_substep": True}
    seconds, text = estimate_wall_s(config, {"coupled": {"scenes": [entry]}})
    simulated = 1300.0 + 200.0
    assert seconds == pytest.approx(simulated / 0.01 * 0.080
                                    + simulated / config.derived["dt_dem"] * 0.04e-3)
    assert "at most" in text and "Δt = 0.01" in text


def test_version_is_the_installed_distributions():
    from importlib import metadata

    import bedload

    assert bedload.__version__ == metadata.version("bedload")
