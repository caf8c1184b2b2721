"""The Ray backend: its rows equal the local pool's row for row, a killed worker's task is
retried with no row lost or doubled, a deterministic failure fails once, and `run` / `sweep` take
``--backend ray``.  One local Ray of 2 CPUs for the whole module (starting Ray costs seconds)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import ray  # the `ray` extra, which `make install` and CI install: missing, this file fails, never skips

from ste_bench import load_env  # noqa: E402
from ste_bench.runner import records  # noqa: E402
from ste_bench.runner.episode import PlannerError  # noqa: E402
from ste_bench.runner.evaluate import evaluate  # noqa: E402
from ste_bench.sim.scenario import frozen_eval_scenarios  # noqa: E402

from .cli_harness import ROOT, rows_without_timings  # noqa: E402

T = "tests.planners_for_tests:"
# env1's frozen scenarios with a small filter and short episodes (like test_cli_faults.py's FAST).
ENV = load_env("env1").replace(n_particles=150, max_steps=12)
SCENARIOS = frozen_eval_scenarios(ENV)[:8]


@pytest.fixture(scope="module")
def ray_backend():

    from ste_bench.runner.ray_backend import RayBackend, init_ray

    address = os.environ.pop("RAY_ADDRESS", None)  # never a cluster someone else started
    try:
        assert init_ray(2)  # a private local Ray: no dashboard, short temp dir, 2 CPUs
        yield RayBackend(2)
    finally:
        ray.shutdown()
        if address is not None:
            os.environ["RAY_ADDRESS"] = address


def _local(tmp_path, spec, config, scenarios=SCENARIOS):
    """The reference rows: in this process (equal to the local pool's with any --workers: test_evaluate)."""
    return evaluate(spec, config, ENV, scenarios, workers=1, out_dir=tmp_path / "local", progress=False)


@pytest.mark.slow
def test_ray_rows_equal_the_local_pools_row_for_row(ray_backend, tmp_path):
    local = _local(tmp_path, T + "Circler", {})
    res = evaluate(T + "Circler", {}, ENV, SCENARIOS, workers=2, out_dir=tmp_path / "ray", progress=False,
                   backend=ray_backend)
    assert res.n_new == len(SCENARIOS)
    a, b = rows_without_timings(local.run_dir), rows_without_timings(res.run_dir)
    assert list(b["scenario_id"]) == [s.scenario_id for s in SCENARIOS]
    assert a.equals(b)
    assert records.read_manifest(res.run_dir)["runs"][-1]["backend"]["name"] == "ray"
    # The folder is bound to the same config whatever ran it: a local rerun has nothing to do.
    again = evaluate(T + "Circler", {}, ENV, SCENARIOS, workers=1, out_dir=tmp_path / "ray", progress=False)
    assert again.n_new == 0


@pytest.mark.slow
def test_a_killed_worker_is_retried_and_no_row_is_lost_or_doubled(ray_backend, tmp_path):
    marker = tmp_path / "killed.marker"
    victim = SCENARIOS[5]  # not the first (its warm-up runs before the episodes)
    config = {"marker": str(marker), "kill_start_x": float(victim.start_x)}
    spec = T + "KillsItsWorkerOnce"
    res = evaluate(spec, config, ENV, SCENARIOS, workers=2, out_dir=tmp_path / "ray", progress=False,
                   backend=ray_backend)
    assert marker.exists(), "the planted kill never happened"
    rows = rows_without_timings(res.run_dir)
    assert list(rows["scenario_id"]) == [s.scenario_id for s in SCENARIOS]  # each once, in order
    # The same planner with the marker already there (no kill) in the local pool gives the same rows.
    local = _local(tmp_path, spec, config)
    assert rows_without_timings(local.run_dir).equals(rows)


@pytest.mark.slow
def test_a_deterministic_failure_fails_once_naming_the_scenario(ray_backend, tmp_path):
    log = tmp_path / "attempts.log"
    bad = SCENARIOS[3]
    config = {"log": str(log), "fail_start_x": float(bad.start_x)}
    with pytest.raises(PlannerError, match=rf"planted deterministic failure \(scenario {bad.scenario_id},"):
        evaluate(T + "CountsAttemptsAndFails", config, ENV, SCENARIOS, workers=2, out_dir=tmp_path,
                 progress=False, backend=ray_backend)
    assert log.read_text().count("attempt") == 1  # never retried
    d = records.run_dir(tmp_path, "env1", "counts_attempts_and_fails")
    assert records.read_manifest(d)["runs"][-1]["status"] == "failed"
    kept = records.load_results(d)["scenario_id"].tolist()
    assert kept == [s.scenario_id for s in SCENARIOS[: len(kept)]] and bad.scenario_id not in kept


@pytest.mark.slow
def test_run_with_backend_ray_through_the_cli(ray_backend, tmp_path, monkeypatch, capsys):
    from ste_bench.cli import main

    monkeypatch.chdir(tmp_path)
    fast = ["--env", "1", "--env-set", "n_particles=150", "--env-set", "max_steps=12", "--no-progress"]
    args = ["run", "--agent", T + "Circler", "--episodes", "6", *fast]
    assert main([*args, "--out", "L"]) == 0
    assert main([*args, "--out", "R", "--backend", "ray", "--workers", "2"]) == 0
    assert "6 new" in capsys.readouterr().out
    assert rows_without_timings(tmp_path / "L/env1/circler").equals(rows_without_timings(tmp_path / "R/env1/circler"))
    assert ray.is_initialized()  # the CLI used the Ray it found and left it running


@pytest.mark.slow
def test_sweep_on_ray_runs_the_cells_and_a_failing_cell_fails_once(ray_backend, tmp_path, monkeypatch):
    import textwrap

    from ste_bench.sweep import run_sweep
    from ste_bench.sweep.spec import load_spec

    monkeypatch.chdir(tmp_path)
    spec = tmp_path / "s.toml"
    spec.write_text(textwrap.dedent(f"""
        [defaults]
        envs = ["env1"]
        episodes = 6
        out = "R"
        env_set = {{ n_particles = 150, max_steps = 12 }}
        [[cells]]
        planner = "{T}Circler"
        [[cells]]
        planner = "{T}ReturnsNaNLater"
        env_set = {{ n_particles = 150, max_steps = 12, convergence_threshold = 1e-9 }}
        [[cells]]
        planner = "{T}ConstantHeading"
        config = {{ heading = "north" }}
        [[cells]]
        planner = "head_to_estimate"
    """))
    lines = []
    result = run_sweep(load_spec(spec), backend=ray_backend, workers=2, progress=False, echo=lines.append)
    failed = {u.cell.planner.split(":")[-1]: u.message for u in result.failures}
    assert set(failed) == {"ReturnsNaNLater", "ConstantHeading"}, failed
    assert "non-finite" in failed["ReturnsNaNLater"] or "nan" in failed["ReturnsNaNLater"].lower()
    assert "heading" in failed["ConstantHeading"]
    assert result.evaluated == 2
    local = _local(tmp_path, T + "Circler", {}, frozen_eval_scenarios(ENV)[:6])
    assert rows_without_timings(local.run_dir).equals(rows_without_timings(tmp_path / "R/env1/circler"))
    assert len(records.load_results(tmp_path / "R/env1/head_to_estimate")) == 6


@pytest.mark.slow
def test_run_each_returns_each_result_or_its_exception(ray_backend):
    import operator

    got = sorted(ray_backend.run_each(operator.truediv, [(1, 2), (1, 0), (3, 1)]), key=lambda r: r[0])
    assert [(i, r) for i, r, e in got if e is None] == [(0, 0.5), (2, 3.0)]
    assert isinstance(got[1][2], ZeroDivisionError) and got[1][1] is None


def test_an_unreachable_ray_address_is_refused_in_one_line():
    from ste_bench.runner.ray_backend import _check_reachable

    with pytest.raises(ValueError, match=r"nothing answers at RAY_ADDRESS=127\.0\.0\.1:1 .*ray start --head"):
        _check_reachable("127.0.0.1:1")


def _descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (from /proc's parent links)."""
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    out, frontier = [], [pid]
    while frontier:
        p = frontier.pop()
        kids = [c for c, pp in parents.items() if pp == p]
        out += kids
        frontier += kids
    return out


@pytest.mark.slow
def test_a_lost_raylet_ends_the_run_in_one_line_and_a_failed_record(tmp_path):
    """The driver's raylet killed (-9) mid-run: the run ends in one ste-bench line after Ray's own, and its
    record says "failed" with the rows it kept."""
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    proc = subprocess.Popen([sys.executable, "-m", "ste_bench.cli", "run", "--agent", "infotaxis", "--env", "1",
                             "--env-set", "n_particles=300", "--episodes", "200", "--workers", "1", "--backend", "ray",
                             "--out", "R", "--no-progress"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**env, "PYTHONPATH": str(ROOT)})
    manifest = tmp_path / "R" / "env1" / "infotaxis" / records.MANIFEST_NAME
    deadline = time.monotonic() + 120
    raylets = []
    while not raylets:
        assert time.monotonic() < deadline and proc.poll() is None, "the run ended before its raylet was found"
        time.sleep(0.5)
        if manifest.exists():
            raylets = [p for p in _descendants(proc.pid)
                       if "raylet/raylet" in Path(f"/proc/{p}/cmdline").read_bytes().decode(errors="replace")]
    os.kill(raylets[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode != 0
    mine = [line for line in err.splitlines() if line.startswith("ste-bench: error:")]
    # Which of the two says it depends on where the driver was: in a Ray call (Ray raises, the run stamps
    # itself) or not (Ray exits the process, its watcher stamps the record).  Either way: one line.
    assert len(mine) == 1 and "rerun" in mine[0], err[-3000:]
    assert "the run ended without finishing" in mine[0] or "Ray lost the task's worker or node" in mine[0], mine
    run = json.loads(manifest.read_text())["runs"][-1]
    assert run["status"] == "failed" and run["n_new"] == len(records.load_results(manifest.parent))
