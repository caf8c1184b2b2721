"""Validation curves: snapshots load as checkpoints, and ``ste-bench curve`` scores every point once."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common import profiles, training
from ste_bench.agents.common.binding import bind_checkpoint
from ste_bench.curve import CURVE_COLUMNS, CURVE_CSV, curve_points, score_curve


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A 60-step PC-DQN training with snapshots at 20 and 40 env steps."""
    from ste_bench.agents.pc_dqn import PCDQN

    mp = pytest.MonkeyPatch()
    tiny = profiles.TrainingProfile("tiny", total_steps=60, max_episodes=0, learning_starts=20, buffer_size=1000,
                                    batch_size=16, checkpoint_every=20, log_every_episodes=5, n_particles=100,
                                    max_steps=10)
    mp.setitem(profiles.PROFILES, "tiny", tiny)
    mp.setattr(training, "snapshot_steps", lambda profile: (20, 40))
    try:
        yield PCDQN().learn("env1", "tiny", tmp_path_factory.mktemp("curve"), seed=0, progress=False)
    finally:
        mp.undo()


def test_the_points_are_the_recorded_snapshots_then_the_final_model_once_complete(trained):
    manifest = ckpt.read_manifest(trained)
    assert [(s, final) for s, _, final in curve_points(trained, manifest)] == [(20, False), (40, False), (60, True)]
    running = {**manifest, "status": "running"}
    assert [s for s, _, _ in curve_points(trained, running)] == [20, 40]


def test_a_snapshot_loads_as_the_model_at_its_steps(trained):
    from ste_bench.agents.pc_dqn import PCDQN

    manifest = ckpt.read_manifest(trained)
    planner = PCDQN(checkpoint=ckpt.snapshot_path(trained, 20))
    recorded = planner.config()["checkpoint"]
    assert recorded["env_steps"] == 20 and recorded["snapshot"] is True
    assert recorded["model_sha256"] == manifest[ckpt.SNAPSHOTS_KEY]["20"] != manifest["model_sha256"]
    final = PCDQN(checkpoint=trained).config()["checkpoint"]
    assert final["env_steps"] == 60 and "snapshot" not in final
    assert bind_checkpoint(ckpt.snapshot_path(trained, 40), "env1").label == "tiny-step40"


def test_a_snapshot_the_manifest_does_not_record_or_a_damaged_one_is_refused(trained, tmp_path):
    import shutil

    from ste_bench.agents.pc_dqn import PCDQN

    copy = tmp_path / "copy"
    shutil.copytree(trained, copy)
    stray = ckpt.snapshot_path(copy, 30)
    shutil.copy(ckpt.snapshot_path(copy, 20), stray)
    with pytest.raises(ckpt.CheckpointError, match="not a snapshot"):
        bind_checkpoint(stray, "env1")
    with pytest.raises(ckpt.CheckpointError, match="not a snapshot its manifest records"):
        PCDQN(checkpoint=stray)
    damaged = ckpt.snapshot_path(copy, 40)
    damaged.write_bytes(damaged.read_bytes()[:-10])
    with pytest.raises(ckpt.CheckpointError, match="does not match its manifest"):
        PCDQN(checkpoint=damaged)


def test_score_curve_writes_one_row_per_point_and_a_rerun_writes_nothing(trained, tmp_path):
    import shutil

    folder = tmp_path / "t"
    shutil.copytree(trained, folder)
    curve = score_curve(folder, episodes=3, seed=7)
    assert list(curve.columns) == CURVE_COLUMNS and list(curve["env_steps"]) == [20, 40, 60]
    assert list(curve["final"]) == [False, False, True] and curve["best"].sum() == 1
    assert (curve["episodes"] == 3).all()
    on_disk = pd.read_csv(folder / CURVE_CSV)
    assert list(on_disk["env_steps"]) == [20, 40, 60]
    for steps in (20, 40, 60):
        m = json.loads((folder / "curve" / "env1" / f"pc_dqn__step{steps}" / "manifest.json").read_text())
        assert m["config"]["scenarios"] == {"kind": "seed", "seed": 7}  # never the frozen set
    before = {p: p.stat().st_mtime_ns for p in (folder / "curve").rglob("episodes.csv")}
    score_curve(folder, episodes=3, seed=7)
    assert {p: p.stat().st_mtime_ns for p in (folder / "curve").rglob("episodes.csv")} == before


def test_a_folder_with_nothing_to_score_is_one_clear_error(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(ckpt.CheckpointError, match="no manifest.json"):
        score_curve(tmp_path / "empty")


def test_an_unfinished_training_is_refused_with_its_resume_command_but_its_snapshots_load(trained, tmp_path, capsys):
    import shutil

    from ste_bench.cli import main

    copy = tmp_path / "train" / "env1" / "pc_dqn" / "tiny-seed0"
    shutil.copytree(trained, copy)
    m = ckpt.read_manifest(copy)
    (copy / ckpt.MANIFEST_NAME).write_text(json.dumps({**m, "status": "interrupted"}))
    with pytest.raises(ckpt.CheckpointError, match="ste-bench train --agent pc_dqn --env env1 --profile tiny --seed 0"):
        bind_checkpoint(copy, "env1")
    assert bind_checkpoint(copy, "env1", allow_incomplete=True).label == "tiny-incomplete60"
    assert bind_checkpoint(ckpt.snapshot_path(copy, 20), "env1").label == "tiny-step20"
    rc = main(["run", "--agent", "pc_dqn", "--env", "1", "--checkpoint", str(copy), "--episodes", "1",
               "--out", str(tmp_path / "res"), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "unfinished training" in err[0] and "--allow-incomplete" in err[0]
    assert not (tmp_path / "res").exists()
    rc = main(["audit", "--agent", "pc_dqn", "--env", "1", "--checkpoint", str(copy), "--episodes", "1",
               "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and "unfinished training" in err[-1]
