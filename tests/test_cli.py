"""The ste-bench CLI: one-line errors with exit code 2, path-loaded agents, resume, repair, summary."""

import subprocess
import sys
from pathlib import Path

import pytest

from ste_bench.cli import main, parse_config, parse_config_value
from tests.cli_harness import TINY_TOML

ROOT = Path(__file__).resolve().parents[1]
GO_WEST = "tests.planners_for_tests:GoWest"


@pytest.fixture
def tiny(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.toml").write_text(TINY_TOML)
    return ["--env", "tiny.toml", "--seed", "0", "--no-progress"]


def _one_line_error(capsys):
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ste-bench: error: "), err
    return lines[0]


def test_path_agent_runs_and_prints_the_metrics(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--agent", GO_WEST, "--env", "1", "--episodes", "2", "--no-progress"]) == 0
    out = capsys.readouterr().out
    for text in ("go_west on env1", "SR (converged or stopped, error <= 1 m)", "MTD over", "decision time per step",
                 "out_of_area 2", "frozen eval set"):
        assert text in out
    assert (tmp_path / "results" / "env1" / "go_west" / "episodes.csv").is_file()
    # The same command again resumes: nothing new to run.
    assert main(["run", "--agent", GO_WEST, "--env", "1", "--episodes", "2", "--no-progress"]) == 0
    assert "[0 new, 2 already there]" in capsys.readouterr().out


@pytest.mark.parametrize("args, needle", [
    (["--agent", "no_such_planner", "--env", "1"], "unknown planner"),
    (["--agent", "tests.planners_for_tests:Nope", "--env", "1"], "has no class"),
    (["--agent", GO_WEST, "--env", "7"], "unknown env"),
    (["--agent", GO_WEST, "--env", "1", "--episodes", "0"], "--episodes 0 must be an integer from 1 to 1,000,000"),
    (["--agent", GO_WEST, "--env", "1", "--seed", "3", "--episodes", "1000000000000"],
     "--episodes 1000000000000 must be an integer from 1 to 1,000,000"),
    (["--agent", GO_WEST, "--env", "1", "--episodes", "1001"], "ask for at most 1000 or use --seed S"),
    (["--agent", GO_WEST, "--env", "1", "--workers", "0"], "--workers 0 must be >= 1"),
    (["--agent", GO_WEST, "--env", "1", "--seed", "-1"], "--seed -1 must be >= 0"),
    (["--agent", GO_WEST, "--env", "1", "--config", "novalue"], "KEY=VALUE"),
    (["--agent", GO_WEST, "--env", "1", "--config", "x=[1,"], "does not parse"),
    (["--agent", GO_WEST, "--env", "1", "--config", "x=1"], "rejected its config"),
    (["--agent", GO_WEST, "--env", "1", "--episodes", "many"], "invalid int value"),
    (["--env", "1"], "--agent"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, monkeypatch, capsys, args, needle):
    monkeypatch.chdir(tmp_path)
    assert main(["run", *args, "--no-progress"]) == 2
    assert needle in _one_line_error(capsys)
    assert not (tmp_path / "results").exists()


def test_changed_config_is_refused_and_results_kept(tiny, tmp_path, capsys):
    spec = "tests.planners_for_tests:ConstantHeading"
    assert main(["run", "--agent", spec, *tiny, "--episodes", "2"]) == 0
    csv_path = tmp_path / "results" / "tiny" / "constant_heading" / "episodes.csv"
    before = csv_path.read_bytes()
    capsys.readouterr()
    assert main(["run", "--agent", spec, *tiny, "--episodes", "2", "--config", "heading=0.5"]) == 2
    line = _one_line_error(capsys)
    assert "different config (field planner.config.heading)" in line and "--out NEW_DIR" in line
    assert csv_path.read_bytes() == before


def test_truncated_results_need_repair_which_keeps_a_backup(tiny, tmp_path, capsys):
    assert main(["run", "--agent", GO_WEST, *tiny, "--episodes", "3"]) == 0
    d = tmp_path / "results" / "tiny" / "go_west"
    csv_path = d / "episodes.csv"
    cut = csv_path.read_bytes()[:-10]
    csv_path.write_bytes(cut)
    capsys.readouterr()
    assert main(["run", "--agent", GO_WEST, *tiny, "--episodes", "3"]) == 2
    assert "--repair" in _one_line_error(capsys)
    assert main(["summary", str(d)]) == 2
    assert "--repair" in _one_line_error(capsys)
    assert csv_path.read_bytes() == cut
    assert main(["run", "--agent", GO_WEST, *tiny, "--episodes", "3", "--repair"]) == 0
    assert "[1 new, 2 already there]" in capsys.readouterr().out
    backups = list(d.glob("episodes.csv.bak-*"))
    assert len(backups) == 1 and backups[0].read_bytes() == cut


def test_summary_reprints_the_metrics(tiny, tmp_path, capsys):
    assert main(["run", "--agent", GO_WEST, *tiny, "--episodes", "2", "--workers", "1"]) == 0
    assert main(["run", "--agent", "tests.planners_for_tests:Circler", *tiny, "--episodes", "2"]) == 0
    capsys.readouterr()
    assert main(["summary", "results"]) == 0
    out = capsys.readouterr().out
    assert "go_west on tiny" in out and "circler on tiny" in out and out.count("SR (") == 2
    assert main(["summary", "nowhere"]) == 2
    assert "does not exist" in _one_line_error(capsys)


def test_list_shows_registered_planners(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "head_to_estimate" in out and "training-free" in out


def test_parse_config_values():
    assert parse_config(["a=1", "b=0.5", "c=true", "d=word", 'e="two words"', "f=[1, 2]", "g=None"]) == {
        "a": 1, "b": 0.5, "c": True, "d": "word", "e": "two words", "f": [1, 2], "g": None}
    assert parse_config(["a=1", "a=2"]) == {"a": 2}
    for bad in ("1.2.3", "[1,", '"open'):
        with pytest.raises(ValueError, match="does not parse: use a number, true/false, a bare word"):
            parse_config_value(bad)


def test_python_dash_m_and_exit_code_in_a_subprocess(tmp_path):
    run = subprocess.run([sys.executable, "-m", "ste_bench", "run", "--agent", "nope", "--env", "2"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and run.stderr.startswith("ste-bench: error: unknown planner")
    assert not (tmp_path / "results").exists()


def test_env_set_overrides_are_validated():
    from ste_bench.cli import apply_env_overrides
    from ste_bench.envs import load_env

    env = load_env("env1")
    changed = apply_env_overrides(env, ["convergence_metric=normalised_std", "q_prior=[0.0, 4000.0]"], frozen=True)
    assert changed.convergence_metric == "normalised_std" and changed.q_prior == (0.0, 4000.0)
    assert changed.fingerprint() != env.fingerprint()
    with pytest.raises(ValueError, match="not an editable env field"):
        apply_env_overrides(env, ["nonsense=1"], frozen=True)
    with pytest.raises(ValueError, match="--seed S"):
        apply_env_overrides(env, ["D_range=[1.0, 2.0]"], frozen=True)
    assert apply_env_overrides(env, ["D_range=[1.0, 2.0]"], frozen=False).D_range == (1.0, 2.0)
    with pytest.raises(ValueError, match="convergence_metric"):
        apply_env_overrides(env, ["convergence_metric=furlongs"], frozen=True)


def test_compare_pairs_two_planners_on_shared_scenarios(tiny, tmp_path, capsys):
    assert main(["run", "--agent", "head_to_estimate", "--episodes", "4", *tiny]) == 0
    assert main(["run", "--agent", "random_heading", "--episodes", "4", *tiny]) == 0
    capsys.readouterr()
    assert main(["compare", "results/tiny/head_to_estimate", "results/tiny/random_heading"]) == 0
    out = capsys.readouterr().out
    assert "4 shared scenarios" in out and "McNemar" in out and "SR A - B" in out
    # Another draw (--seed 1) has the same ids but other scenarios: refused, not silently paired.
    other = ["--env", "tiny.toml", "--seed", "1", "--no-progress", "--out", "other"]
    assert main(["run", "--agent", "random_heading", "--episodes", "4", *other]) == 0
    capsys.readouterr()
    assert main(["compare", "results/tiny/head_to_estimate", "other/tiny/random_heading"]) == 2
    assert "same draw" in _one_line_error(capsys)
    assert main(["compare", "results/tiny/head_to_estimate", "nowhere"]) == 2
    assert "no episodes.csv" in _one_line_error(capsys)
