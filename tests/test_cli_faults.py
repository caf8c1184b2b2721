"""Faults against `ste-bench run` as a user meets them: failing planners with any number of
workers, two writers on one folder, kill -9 / SIGTERM.  Each asserts the exit code, the one stderr line,
and that the files already on disk are unchanged.  Disks, names, pipes, checkpoints and `compare`:
``test_cli_faults_disk.py``."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from ste_bench import load_env
from ste_bench.runner import records
from ste_bench.sim.scenario import frozen_eval_scenarios

from .cli_faults_common import FAST, T, run_fast
from .cli_harness import ROOT, one_error_line, rows_without_timings, run_cli

SCENARIOS = frozen_eval_scenarios(load_env("env1"))


# ----------------------------------------------------------------------------- failing planners

@pytest.mark.parametrize("workers", ["1", "2"])
def test_failing_planner_ends_the_run_keeps_earlier_rows_and_names_the_scenario(tmp_path, workers):
    bad = SCENARIOS[3]
    t0 = time.monotonic()
    res = run_fast(["--agent", T + "FailsOnScenario", "--config", f"fail_start_x={bad.start_x!r}", "--episodes", "8",
                    "--workers", workers, "--out", "R"], tmp_path, timeout=90)
    assert time.monotonic() - t0 < 60
    line = one_error_line(res)
    assert res.rc == 1
    assert "FailsOnScenario" in line and "RuntimeError: planted failure" in line and "scenario 3" in line
    d = tmp_path / "R" / "env1" / "fails_on_scenario"
    assert list(records.load_results(d)["scenario_id"]) == [0, 1, 2]
    assert records.read_manifest(d)["runs"][-1]["status"] == "failed"


@pytest.mark.parametrize("planner", ["RaisesInAct", "ReturnsNaNLater"])
def test_planner_failing_in_the_warm_up_with_two_workers_never_hangs(tmp_path, planner):
    t0 = time.monotonic()
    res = run_fast(["--agent", T + planner, "--episodes", "6", "--workers", "2", "--out", "R"], tmp_path, timeout=90)
    assert time.monotonic() - t0 < 60
    line = one_error_line(res)
    assert res.rc == 1 and "scenario 0" in line and planner in line
    # No worker outlives the run.
    out = subprocess.run(["pgrep", "-f", "multiprocessing.spawn"], capture_output=True, text=True)
    assert str(os.getpid()) not in out.stdout


def test_debug_shows_the_planner_traceback(tmp_path):
    res = run_fast(["--agent", T + "RaisesInAct", "--episodes", "1", "--out", "R"], tmp_path,
                   env={"STE_BENCH_DEBUG": "1"})
    assert res.rc == 1 and "Traceback" in res.err and "boom in act" in res.err
    assert res.err.strip().splitlines()[-1].startswith("ste-bench: error: ")


# ----------------------------------------------------------------------------- one writer per folder

def test_a_second_writer_is_refused_and_no_row_is_doubled(tmp_path):
    proc, args, d = _start_slow(tmp_path, n=400)  # long enough to be still writing when B starts
    second = run_cli(args, tmp_path)
    still_running = proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert still_running, "the first run ended before the second started; the test proves nothing"
    line = one_error_line(second)
    assert second.rc == 2 and "another ste-bench run is writing" in line
    ids = records.load_results(d)["scenario_id"].tolist()
    assert ids == list(range(len(ids))) and len(ids) >= 3  # every row once, in order
    assert [r["status"] for r in records.read_manifest(d)["runs"]] == ["terminated"]  # B left no record


# ----------------------------------------------------------------------------- kill -9 and SIGTERM

def _start_slow(tmp_path, n=20, workers="1"):
    args = ["run", "--agent", T + "SlowCircler", "--config", "sleep_s=0.005", "--episodes", str(n),
            "--workers", workers, "--out", "R", *FAST]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "ste_bench.cli", *args], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    csv_path = tmp_path / "R" / "env1" / "slow_circler" / records.CSV_NAME
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if csv_path.exists() and csv_path.read_text().count("\n") >= 4:  # header + 3 rows
            break
        time.sleep(0.02)
    return proc, args, csv_path.parent


def test_kill_9_is_recorded_as_interrupted_and_the_rerun_completes_the_same_rows(tmp_path):
    proc, args, d = _start_slow(tmp_path)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=30)
    truncated = records.read_rows(d / records.CSV_NAME)[1] is not None  # killed mid-write: --repair
    res = run_cli([*args, "--repair"] if truncated else args, tmp_path)
    assert res.rc == 0, res.err
    runs = records.read_manifest(d)["runs"]
    assert [r["status"] for r in runs] == ["interrupted", "complete"]
    # Every row exactly once, equal to an uninterrupted run's.
    # (in-process: the same CLI entry point, without a second interpreter start)
    from ste_bench.cli import main

    assert main([*args[:-len(FAST) - 2], "--out", str(tmp_path / "CLEAN"), *FAST]) == 0
    assert rows_without_timings(d).equals(rows_without_timings(tmp_path / "CLEAN" / "env1" / "slow_circler"))


@pytest.mark.parametrize("workers", ["1", "2"])
def test_sigterm_says_how_many_rows_were_kept(tmp_path, workers):
    proc, args, d = _start_slow(tmp_path, n=400, workers=workers)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "terminated (SIGTERM)" in err and "rows kept" in err
    n = len(records.load_results(d))
    assert f"{n} in all" in err
    assert records.read_manifest(d)["runs"][-1]["status"] == "terminated"
