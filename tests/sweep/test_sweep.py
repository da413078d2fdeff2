"""``bedload sweep`` on real Dask clusters with the tiniest coupled scene (3 × 4 × 3 d, 12
grains, d/Δx = 4, to t = 0.6/Γ̇): two cases on worker processes (and on a worker thread), one
of them stopped after its first checkpoint (its worker killed, or the task raising and retried
through ``retries=``), which resumes from the checkpoint and writes the run file of the
uninterrupted case bit for bit, and a second sweep that skips both; a scheduler given by
address; failed cases reported while the others go on. The record's results across cases are
tested in tests/sweep/test_sweep_results.py."""

from __future__ import annotations

import functools
import json
import os
import sys
from pathlib import Path

import cloudpickle
import numpy as np
import pytest
from conftest import run_file_datasets, tiny_text

from bedload.cli import main
from bedload.errors import BedloadError
from bedload.sweep import engine, tasks
from bedload.sweep.command import SummaryTable, select_configs, sweep

# the interrupted task below travels to worker processes by value, not as an import of this file
cloudpickle.register_pickle_by_value(sys.modules[__name__])


def case_folder(folder: Path, cases: dict[str, float]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for name, shields in cases.items():
        (folder / f"{name}.toml").write_text(tiny_text("ignored.h5", physics={"shields": shields}))
    return folder


def record(runs: Path) -> dict[str, dict]:
    return {c["case"]: c for c in json.loads((runs / "sweep.json").read_text())["cases"]}


def interrupted_task(spec: tasks.CaseSpec, topic: str, marker: str, how: str) -> dict:
    """The sweep's task, except that the first attempt of the case ``cut`` stops right after
    its first checkpoint past t = 0: its worker process dies (``kill``) or it raises an error
    that is no ``BedloadError`` (``raise``), which Dask retries."""
    from bedload.simulation import Simulation

    original = Simulation.write_checkpoint

    def write_checkpoint(self, path=None):
        target = original(self, path)
        if spec.name.startswith("cut") and self.model.time > 0 and not os.path.exists(marker):
            Path(marker).write_text(f"{self.model.time}")
            if how == "kill":
                os._exit(1)
            raise RuntimeError("the worker went away")
        return target

    Simulation.write_checkpoint = write_checkpoint
    try:
        return tasks.run_case_task(spec, topic)
    finally:
        Simulation.write_checkpoint = original


@pytest.mark.parametrize("how, processes", [("kill", True), ("raise", False)])
def test_a_task_stopped_after_a_checkpoint_resumes_and_matches_the_uninterrupted_one(
        tmp_path, capsys, how, processes):
    """Two cases, ``whole`` and ``cut`` (the same config), on two worker processes (``kill``)
    or one worker thread (``raise``); then the command finds both done and skips them."""
    configs = case_folder(tmp_path / "configs", {"whole": 0.67, "cut": 0.67})
    runs = tmp_path / "runs"
    specs = [tasks.case_spec(configs / f"{n}.toml", runs) for n in ("whole", "cut")]
    marker = tmp_path / "stopped_at"
    task = functools.partial(interrupted_task, marker=str(marker), how=how)
    options = engine.EngineOptions(workers=2 if processes else 1, threads_per_worker=1,
                                   processes=processes, dashboard_address=None)
    outcomes = sweep(specs, options, retries=1, task=task)
    out = capsys.readouterr().out
    kind = "processes" if processes else "threads"
    assert f"LocalCluster: {2 if processes else 1} worker {kind} of 1 threads" in out
    assert [o["state"] for o in outcomes] == ["done", "done"]
    stopped_at = float(marker.read_text())
    sittings = json.loads((runs / "cut_dx4.sittings.json").read_text())
    assert [s["resumed"] for s in sittings] == [False, True]
    assert sittings[1]["t_from"] == pytest.approx(stopped_at) and 0 < stopped_at < 0.6
    whole, cut = run_file_datasets(runs / "whole_dx4.h5"), run_file_datasets(runs / "cut_dx4.h5")
    assert sorted(whole) == sorted(cut) and len(whole["snapshots/t"]) == 7
    for key in whole:
        np.testing.assert_array_equal(cut[key], whole[key], err_msg=key)
    for name in ("whole_dx4", "cut_dx4"):
        for suffix in (".chk.h5", "_profiles_hg1.h5", "_fits.json", ".sweep.json"):
            assert (runs / f"{name}{suffix}").exists(), suffix
    # the 3 d box is all wall region: its fits are recorded as not made, not as a failure
    assert len(outcomes[0]["fit_errors"]) == 4
    stamp = (runs / "whole_dx4.h5").stat().st_mtime_ns

    assert main(["sweep", str(configs), "--runs", str(runs)]) == 0
    out = capsys.readouterr().out
    assert "LocalCluster" not in out  # nothing left to run: no cluster started
    cases = record(runs)
    assert {c["state"] for c in cases.values()} == {"skipped"}
    assert cases["whole_dx4"]["sittings"] == 1 and cases["cut_dx4"]["sittings"] == 2
    assert (runs / "whole_dx4.h5").stat().st_mtime_ns == stamp
    ladder_reads_the_finished_case(runs, "cut_dx4", sittings)


def ladder_reads_the_finished_case(runs: Path, name: str, sittings: list[dict]) -> None:
    """``bedload ladder`` takes a finished sweep case as a resolved entry: the marker's window,
    the sittings' wall time, the run's flux over the window."""
    from bedload.ladder.cases import LadderCase
    from bedload.ladder.pipeline import sweep_entry

    marker = json.loads((runs / f"{name}.sweep.json").read_text())
    entry, ds = sweep_entry(LadderCase(name, "none.toml", "tiny", sweep=name), runs, None)
    assert ds is not None and entry["key"] == "dx4" and entry["rung"] == "resolved"
    assert entry["window"] == marker["protocol"]["window"] and entry["t_end"] == marker["t_end"]
    assert entry["wall_s"] == pytest.approx(sum(s["wall_s"] for s in sittings))
    assert entry["q_band"][0] <= entry["q"] <= entry["q_band"][1]


def test_a_running_scheduler_by_address_and_failed_cases_beside_a_finished_one(tmp_path, capsys):
    from distributed import LocalCluster

    configs = case_folder(tmp_path / "configs", {"a": 0.67, "c": 0.67})
    (configs / "broken.toml").write_text(tiny_text("ignored.h5", particles={"count": -3}))
    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / "c_dx4.h5").write_text("not a run of this sweep")  # a run file without its checkpoint
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        code = main(["sweep", str(configs), "--runs", str(runs), "--scheduler", cluster.scheduler_address])
    out = capsys.readouterr().out
    assert code == 1
    assert f"scheduler {cluster.scheduler_address}: 1 worker threads" in out
    cases = record(runs)
    assert cases["a_dx4"]["state"] == "done"
    assert cases["c_dx4"]["state"] == "failed" and "has no checkpoint" in cases["c_dx4"]["reason"]
    assert cases["broken"]["state"] == "failed" and "particles.count" in cases["broken"]["reason"]
    assert "2 failed" in out and "\n" not in cases["c_dx4"]["reason"]
    # again: the failure is remembered, nothing runs; with --retry-failed it runs and fails anew
    assert main(["sweep", str(configs), "--runs", str(runs)]) == 1
    out = capsys.readouterr().out
    assert "LocalCluster" not in out
    again = record(runs)["c_dx4"]
    assert again["state"] == "failed" and "has no checkpoint" in again["reason"]
    assert "--retry-failed runs it again" in again["reason"]
    assert main(["sweep", str(configs), "--runs", str(runs), "--retry-failed", "--workers", "1"]) == 1
    out = capsys.readouterr().out
    assert "LocalCluster" in out and "--retry-failed" not in record(runs)["c_dx4"]["reason"]


@pytest.mark.parametrize("argv, message", [
    (["sweep", "no/such/folder"], "no/such/folder: no such folder of case configs"),
    (["sweep", "{configs}", "--only", "rep9*"], "no *.toml case configs matching --only 'rep9*'"),
    (["sweep", "{configs}", "--scheduler", "tcp://127.0.0.1:1", "--cluster", "slurm"], "exclude each other"),
    (["sweep", "{configs}", "--cores", "4"], "--cores: only with --cluster"),
    (["sweep"], "give CONFIG_DIR"),
    (["sweep", "{configs}", "--scheduler", "tcp://127.0.0.1:1"], "no scheduler answers"),
])
def test_bad_input_is_one_line(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 0.5)
    configs = case_folder(tmp_path / "configs", {"a": 0.67})
    argv = [a.format(configs=configs) for a in argv] + ["--runs", str(tmp_path / "runs")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("bedload: error: ") and message in err[0]


def test_bad_option_values_are_refused(capsys):
    for argv in (["sweep", "x", "--workers", "0"], ["sweep", "x", "--t-end", "-1"],
                 ["sweep", "x", "--cluster", "lsf"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
    assert capsys.readouterr().err.count("error:") == 3


def test_the_config_hash_follows_what_changes_the_results(tmp_path):
    configs = case_folder(tmp_path, {"a": 0.67})
    spec = tasks.case_spec(configs / "a.toml", tmp_path / "runs")
    base = tasks.config_digest(spec.config())
    assert tasks.config_digest(spec.config(threads=2)) == base  # same bits on any thread count
    longer = tasks.case_spec(configs / "a.toml", tmp_path / "runs", t_end=0.8)
    finer = tasks.case_spec(configs / "a.toml", tmp_path / "runs", resolution=5)
    assert finer.name == "a_dx5" and longer.name == "a_dx4"
    assert len({base, tasks.config_digest(longer.config()), tasks.config_digest(finer.config())}) == 3
    assert tasks.averaging_window(1300.0) == tasks.PAPER_WINDOW
    assert tasks.averaging_window(2000.0) == (550.0, 2000.0)
    assert tasks.averaging_window(0.6) == pytest.approx((0.6 * 550 / 1300, 0.6))


def test_summary_table_rows_and_eta(capsys):
    table = SummaryTable(["a", "b"])
    table.update("a", {"case": "a", "state": "running", "t_end": 100.0})
    table.update("a", {"case": "a", "phase": "run", "t": 40.0, "t_end": 100.0, "rate": 30.0})
    table.update("b", {"case": "b", "state": "failed", "reason": "a.toml: bad key"})
    assert table.cells("a") == ("a", "running", "40/100", "30 min 00 s")
    assert table.cells("b")[1] == "failed: a.toml: bad key"
    lines = table.lines()
    assert lines[0].split() == ["case", "state", "t", "(1/Γ̇)", "ETA"] and len(lines) == 3


def test_engine_walltime_and_job_scripts(monkeypatch):
    assert engine.walltime_seconds("12:00:00") == 43200 and engine.walltime_seconds("1-00:30:00") == 88200
    assert engine.walltime_seconds("90") == 5400
    with pytest.raises(BedloadError, match="HH:MM:SS"):
        engine.walltime_seconds("12h")
    options = engine.EngineOptions(cluster="slurm", cores=16, walltime="12:00:00")
    monkeypatch.setitem(sys.modules, "dask_jobqueue", None)  # as if not installed
    with pytest.raises(BedloadError, match=r"pip install 'bedload\[cluster\]'"):
        engine.job_cluster(options, 1)
    monkeypatch.undo()
    pytest.importorskip("dask_jobqueue")
    with engine.job_cluster(options, 1) as cluster:
        script = cluster.job_script()
    assert "--resources case=1" in script and f"--lifetime {43200 - 300}s" in script
    assert "--nthreads 16" in script and "#SBATCH -t 12:00:00" in script


def test_only_takes_several_globs(tmp_path):
    folder = tmp_path / "configs"
    folder.mkdir()
    for stem in ("rep1_theta0.67", "rep1_theta0.33", "rep0.1_theta0.67", "rep10_theta0.67"):
        (folder / f"{stem}.toml").write_text("")
    chosen = select_configs(folder, ["rep1_theta0.67", "rep0.1_*"])
    assert [p.stem for p in chosen] == ["rep0.1_theta0.67", "rep1_theta0.67"]
