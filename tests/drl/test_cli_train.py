"""`ste-bench train` and `ste-bench run --checkpoint`: the path a user takes, and its one-line errors."""

from __future__ import annotations

import json

from ste_bench.cli import main


def test_train_then_run_with_checkpoint(tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["train", "--agent", "cig_rl", "--env", "1", "--profile", "smoke", "--out", str(out),
                 "--no-progress"]) == 0
    directory = out / "train" / "env1" / "cig_rl" / "smoke-seed0"
    assert (directory / "model.zip").exists()
    printed = capsys.readouterr().out
    assert "env steps 400" in printed and "--checkpoint" in printed
    assert "evaluate: ste-bench run --agent cig_rl --env 1 --checkpoint" in printed  # the --env as given: run takes it
    assert main(["run", "--agent", "cig_rl", "--env", "1", "--episodes", "2", "--checkpoint", str(directory),
                 "--out", str(out), "--no-progress", "--env-set", "max_steps=10"]) == 0
    run_dir = out / "env1" / "cig_rl__smoke"  # results say which profile produced them
    manifest = json.loads((run_dir / "manifest.json").read_text())
    assert manifest["config"]["planner"]["config"]["checkpoint"]["profile"] == "smoke"
    assert len((run_dir / "episodes.csv").read_text().splitlines()) == 3


def test_train_errors_are_one_line(tmp_path, capsys):
    cases = [
        (["--agent", "infotaxis", "--env", "1"], "training-free"),
        (["--agent", "cig_rl", "--env", "1", "--profile", "huge"], "unknown training profile"),
        (["--agent", "cig_rl", "--env", "1", "--variant", "wo_everything"], "unknown cig_rl variant"),
        (["--agent", "nope", "--env", "1"], "unknown planner"),
        (["--agent", "cig_rl", "--env", "1", "--seed", "-1"], "--seed"),
    ]
    for args, needle in cases:
        assert main(["train", *args, "--out", str(tmp_path), "--no-progress"]) == 2
        err = capsys.readouterr().err.strip()
        assert needle in err and len(err.splitlines()) == 1, err


def test_run_with_a_missing_or_corrupt_checkpoint_is_one_line(tmp_path, capsys):
    assert main(["run", "--agent", "cig_rl", "--env", "1", "--episodes", "1", "--checkpoint",
                 str(tmp_path / "none"), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "does not exist" in err and len(err.splitlines()) == 1
    assert main(["run", "--agent", "cig_rl", "--env", "1", "--episodes", "1", "--out", str(tmp_path),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--checkpoint" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "env1").exists(), "a refused run writes nothing"
