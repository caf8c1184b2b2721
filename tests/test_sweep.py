"""`ste-bench sweep`: the spec format, the plan (train / evaluate / skip / unavailable /
failing, with estimated core-hours from measured rates), a smoke sweep that trains, evaluates, resumes
and skips on the rerun, a bad cell that fails once while the others run, stale folders kept unless
--rerun-stale, and the local backend never importing ray."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from ste_bench import sweep
from ste_bench.cli import main
from ste_bench.runner import records
from ste_bench.sweep.spec import SpecError, load_spec

from .cli_harness import ROOT

SPECS = ROOT / "paper_tables" / "specs"
FAST = 'env_set = { n_particles = 150, max_steps = 12 }'


def _spec(tmp_path: Path, body: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return path


# ----------------------------------------------------------------------------- the spec format

def test_paper_spec_lists_every_table_cell():
    spec = load_spec(SPECS / "paper.toml")
    cells = {(c.table, c.planner, c.variant, c.env) for c in spec.cells}
    for planner in ("infotaxis", "entrotaxis", "pc_dqn", "mvg_rddpg", "agdc", "aid_rl", "gmm_ig_rl", "cig_rl",
                    "random_heading", "head_to_estimate"):
        for env in ("env1", "env2"):
            assert any(p == planner and e == env and v == "default" for _, p, v, e in cells), (planner, env)
    ablations = {v for t, p, v, _ in cells if t == "IV"}
    assert ablations == {"wo_curiosity_active", "wo_curiosity", "wo_active_reward", "wo_pf_variance", "wo_decoupled"}
    assert {v for t, _, v, _ in cells if t == "V"} == {"eta_0.5", "eta_1", "eta_2.5", "eta_10"}  # eta 5 = default
    stop = [c for c in spec.cells if c.out == "results/stop_1m"]
    assert stop and all(c.env_set == ("convergence_threshold=1.0",) for c in stop)
    h8 = [c for c in spec.cells if c.variant == "h8"]
    assert h8 and all(c.config == {"n_headings": 8} for c in h8)
    learned = ("pc_dqn", "mvg_rddpg", "agdc", "aid_rl", "gmm_ig_rl", "cig_rl")
    assert all(c.seeds == (0, 1, 2) for c in spec.cells if c.planner in learned and c.table == "III")


@pytest.mark.parametrize("body, match", [
    ("[[cells]]\nplanner = 'infotaxis'\nepisode = 3\n", r"cell 1 \(infotaxis\): unknown key\(s\) episode"),
    ("[[cells]]\nplanner = 'infotaxis'\nseeds = [-1]\n", "seed -1 must be >= 0"),
    ("[[cells]]\nplanner = 'infotaxis'\nenv = 'env1'\nenvs = ['env2']\n", "give env or envs, not both"),
    ("[[cells]]\nplanner = 'infotaxis'\nconfig = 3\n", r"config must be a table, e\.g\. .* got an integer \(3\)"),
    ("[[cells]]\nenv = 'env1'\n", "needs planner"),
    ("[defaults]\nworkers = 2\n[[cells]]\nplanner = 'x'\n", r"\[defaults\]: unknown key\(s\) workers"),
    ("[[cells]\n", "not valid TOML"),
    ("[defaults]\n", "at least one"),
])
def test_a_malformed_spec_is_refused_in_one_line(tmp_path, body, match):
    with pytest.raises(SpecError, match=match):
        load_spec(_spec(tmp_path, body))


def test_a_malformed_spec_through_the_cli_is_bad_input(tmp_path, capsys):
    assert main(["sweep", "--spec", str(_spec(tmp_path, "[[cells]]\nplanner = 1\n"))]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ste-bench: error: spec ")
    assert "planner must be a string, got an integer" in err[0]


# ----------------------------------------------------------------------------- a smoke sweep

@pytest.fixture
def tiny_profile(monkeypatch):
    """A training profile of seconds (the ``smoke`` profile's shape, scaled down) for in-process sweeps."""
    from ste_bench.agents.common import profiles

    tiny = profiles.TrainingProfile("tiny", total_steps=60, max_episodes=0, learning_starts=20, buffer_size=1000,
                                    batch_size=16, checkpoint_every=30, log_every_episodes=5, n_particles=100,
                                    max_steps=10)
    monkeypatch.setitem(profiles.PROFILES, "tiny", tiny)
    return tiny


def test_smoke_sweep_trains_evaluates_resumes_and_a_bad_cell_fails_once(tmp_path, monkeypatch, capsys, tiny_profile):
    monkeypatch.chdir(tmp_path)
    bad = """
    [[cells]]
    table = "bad"
    planner = "tests.planners_for_tests:NoSuchPlanner"

    [[cells]]
    table = "bad"
    planner = "infotaxis"
    variant = "hx"
    config = { n_headings = "many" }
    """
    spec = _spec(tmp_path, (SPECS / "smoke.toml").read_text() + textwrap.dedent(bad))
    out = Path("results/_scratch/smoke")
    # An interrupted earlier run: 2 of the 4 random_heading rows are there already.
    from ste_bench import load_env
    from ste_bench.runner.evaluate import evaluate
    from ste_bench.sim.scenario import frozen_eval_scenarios

    env = load_env("env1").replace(n_particles=150, max_steps=12)
    evaluate("random_heading", {}, env, frozen_eval_scenarios(env)[:2], 1, out, progress=False)

    assert main(["sweep", "--spec", str(spec), "--profile", "tiny", "--dry-run"]) == 1  # it plans 2 failures
    dry = capsys.readouterr().out
    assert not (out / "env1" / "infotaxis").exists()  # a dry run runs nothing
    assert "random_heading env1" in dry and "evaluate (2 of 4 episodes)" in dry
    assert "train (60 steps)" in dry and "after training (4 episodes)" in dry
    assert dry.count("FAILS:") == 2 and "has no class 'NoSuchPlanner'" in dry
    assert "core-hours" in dry

    assert main(["sweep", "--spec", str(spec), "--profile", "tiny", "--no-progress"]) == 1
    first = capsys.readouterr().out
    summary = first[first.index("sweep done:"):]
    assert "1 trained, 6 evaluated" in summary and "0 not available here, 2 failed" in summary
    assert summary.count("FAILED") == 2 and "n_headings" in summary and "NoSuchPlanner" in summary
    for leaf in ("env1/infotaxis", "env1/infotaxis__h8", "env1/random_heading", "env1/cig_rl__tiny",
                 "stop_1m/env1/head_to_estimate"):
        rows = records.load_results(out / leaf)
        assert list(rows["scenario_id"]) == [0, 1, 2, 3], leaf
    # The validation cell: the same checkpoint on the eval-branch draw --seed 7, its action sampled.
    from ste_bench.sim.scenario import sample_scenarios

    val = records.read_manifest(out / "validation/env1/cig_rl__tiny-stoch")["config"]
    assert val["scenarios"] == {"kind": "seed", "seed": 7} and val["planner"]["config"]["action"] == "stochastic"
    assert list(records.load_results(out / "validation/env1/cig_rl__tiny-stoch")["scenario_id"]) == [
        s.scenario_id for s in sample_scenarios(env, 4, seed=7)]
    stop = records.read_manifest(out / "stop_1m/env1/head_to_estimate")["config"]["env"]["spec"]
    assert stop["convergence_threshold"] == 1.0 and stop["n_particles"] == 150
    train = json.loads((out / "train/env1/cig_rl/tiny-seed0/manifest.json").read_text())
    assert train["status"] == "complete" and train["env_steps"] == 60

    # The rerun finds every cell up to date (the training binding and the results configs match).
    assert main(["sweep", "--spec", str(spec), "--profile", "tiny", "--no-progress"]) == 1
    again = capsys.readouterr().out
    assert "skip (complete, 60 steps)" in again
    assert "0 trained, 0 evaluated" in again and again.count("FAILED") == 2
    assert "plan: 0 to train, 0 to evaluate, 6 up to date" in again


def test_stale_results_are_kept_unless_rerun_stale(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    body = f"""
    [defaults]
    envs = ["env1"]
    episodes = 2
    out = "R"
    {FAST}
    [[cells]]
    planner = "random_heading"
    """
    spec = _spec(tmp_path, body)
    assert main(["sweep", "--spec", str(spec), "--no-progress"]) == 0
    capsys.readouterr()
    manifest = Path("R/env1/random_heading/manifest.json")
    data = json.loads(manifest.read_text())
    data["config"]["planner"]["config"] = {"something": "else"}  # as if the code's defaults had changed
    manifest.write_text(json.dumps(data))
    before = Path("R/env1/random_heading/episodes.csv").read_bytes()

    assert main(["sweep", "--spec", str(spec), "--no-progress"]) == 1
    out = capsys.readouterr().out
    assert "stale (results in R/env1/random_heading were made with a different config (field planner.config" in out
    assert "FAILED random_heading env1 -> R: stale" in out and "--rerun-stale" in out
    assert Path("R/env1/random_heading/episodes.csv").read_bytes() == before  # untouched

    assert main(["sweep", "--spec", str(spec), "--no-progress", "--rerun-stale"]) == 0
    capsys.readouterr()
    moved = list(Path("R/env1").glob("random_heading.stale-*"))
    assert len(moved) == 1 and (moved[0] / "episodes.csv").read_bytes() == before
    assert len(records.load_results("R/env1/random_heading")) == 2


def test_estimates_come_from_measured_rates(tmp_path):
    spec_path = _spec(tmp_path, f"""
    [defaults]
    envs = ["env1"]
    episodes = 10
    out = "{tmp_path / 'R'}"
    train_out = "{tmp_path / 'R'}"
    {FAST}
    [[cells]]
    planner = "random_heading"
    [[cells]]
    planner = "head_to_estimate"
    [[cells]]
    planner = "cig_rl"
    """)
    spec = load_spec(spec_path)
    # Rows of an earlier random_heading run (4 episodes of 0.5 s) and one training manifest (40 steps/s).
    d = tmp_path / "R/env1/random_heading_old"
    d.mkdir(parents=True)
    row = {c: 0 for c in records.HEADER_LINE.strip().split(",")}
    row.update(planner="random_heading", env="env1", variant="old", reason="max_steps", wall_time_s=0.5)
    lines = [records.HEADER_LINE] + [records.format_row({**row, "scenario_id": i}) for i in range(4)]
    (d / records.CSV_NAME).write_text("".join(lines))
    t = tmp_path / "R/train/env1/cig_rl/other-seed0"
    t.mkdir(parents=True)
    (t / "manifest.json").write_text(json.dumps({"agent": "cig_rl", "variant": "default", "profile": {"name": "short"},
                                                 "env": {"name": "env1"}, "env_steps_per_s": 40.0, "env_steps": 400,
                                                 "episodes": 4}))
    rates = sweep.measure_rates(spec)
    assert rates.s_per_episode("random_heading", "env1") == (0.5, "4 rows")
    assert rates.s_per_episode("head_to_estimate", "env1")[0] == sweep.DEFAULT_EVAL_S_PER_EPISODE
    assert rates.steps_per_s("cig_rl", "default", "short") == (40.0, "1 manifest(s)")
    units = sweep.plan(spec, rates=rates)
    by = {u.cell.planner: u for u in units}
    assert by["random_heading"].core_s == pytest.approx(10 * 0.5)
    assert by["head_to_estimate"].core_s == pytest.approx(10 * sweep.DEFAULT_EVAL_S_PER_EPISODE)
    # 150,000 short-profile steps at 40 steps/s, then 10 episodes at the default rate (no cig_rl rows).
    assert by["cig_rl"].core_s == pytest.approx(150_000 / 40.0 + 10 * sweep.DEFAULT_EVAL_S_PER_EPISODE)
    text = sweep.format_plan(spec, units, rates, "local", 2)
    assert "rate: training cig_rl default (short) 40.0 env steps/s [1 manifest(s)]" in text
    assert "rate: evaluating random_heading on env1 0.500 s/episode [4 rows]" in text


def test_import_and_the_local_backend_never_import_ray(tmp_path):
    code = textwrap.dedent(f"""
        import sys
        import ste_bench, ste_bench.cli, ste_bench.sweep, ste_bench.sweep.spec
        from ste_bench import load_env
        from ste_bench.runner.evaluate import evaluate
        from ste_bench.sim.scenario import frozen_eval_scenarios
        if __name__ == "__main__":
            env = load_env("env1").replace(n_particles=100, max_steps=4)
            evaluate("random_heading", {{}}, env, frozen_eval_scenarios(env)[:3], 2, {str(tmp_path)!r}, progress=False)
            print("RAY:", "ray" in sys.modules)
    """)
    script = tmp_path / "probe.py"
    script.write_text(code)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "RAY: False" in out.stdout
