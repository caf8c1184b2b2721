"""Snapshots of a training's model at fixed env steps: the points of its validation curve."""

from __future__ import annotations

import json

import pytest

from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common import profiles, training
from ste_bench.agents.common.profiles import get_profile, snapshot_steps


def test_schedule_is_fixed_env_steps_below_the_budget():
    assert snapshot_steps(get_profile("smoke")) == ()
    assert snapshot_steps(get_profile("short")) == (50_000, 100_000)  # 150k is the final model.zip
    assert snapshot_steps(get_profile("long")) == (50_000, 100_000, 150_000) + tuple(range(200_000, 1_000_000,
                                                                                           100_000))
    paper = snapshot_steps(get_profile("paper"))
    assert paper[:12] == snapshot_steps(get_profile("long")) + (1_000_000,)
    assert paper[12:14] == (2_000_000, 3_000_000) and paper[-1] < get_profile("paper").total_steps


def test_long_is_short_with_a_larger_budget():
    short, long = get_profile("short").to_dict(), get_profile("long").to_dict()
    differs = {k for k in short if short[k] != long[k]}
    assert differs == {"name", "total_steps"} and long["total_steps"] == 1_000_000


@pytest.fixture
def tiny(monkeypatch):
    tiny = profiles.TrainingProfile("tiny", total_steps=60, max_episodes=0, learning_starts=20, buffer_size=1000,
                                    batch_size=16, checkpoint_every=20, log_every_episodes=5, n_particles=100,
                                    max_steps=10)
    monkeypatch.setitem(profiles.PROFILES, "tiny", tiny)
    monkeypatch.setattr(training, "snapshot_steps", lambda profile: (20, 40))
    return tiny


def test_a_training_keeps_each_snapshot_with_its_sha256(tmp_path, tiny):
    from ste_bench.agents.pc_dqn import PCDQN

    d = PCDQN().learn("env1", "tiny", tmp_path, seed=0, progress=False)
    manifest = json.loads((d / ckpt.MANIFEST_NAME).read_text())
    assert set(manifest[ckpt.SNAPSHOTS_KEY]) == {"20", "40"}
    for steps, digest in manifest[ckpt.SNAPSHOTS_KEY].items():
        assert ckpt.sha256_file(ckpt.snapshot_path(d, int(steps))) == digest
    assert sorted(p.name for p in (d / ckpt.SNAPSHOT_DIR).iterdir()) == ["model-20.zip", "model-40.zip"]


def test_a_resume_drops_the_snapshots_its_checkpoint_does_not_record(tmp_path, tiny):
    from ste_bench.agents.pc_dqn import PCDQN

    d = PCDQN().learn("env1", "tiny", tmp_path, seed=0, progress=False)
    manifest = json.loads((d / ckpt.MANIFEST_NAME).read_text())
    # As if killed after the 40-step snapshot but before that checkpoint: the manifest of step 20.
    manifest.update(status="running", snapshots={"20": manifest["snapshots"]["20"]})
    (d / ckpt.MANIFEST_NAME).write_text(json.dumps(manifest))
    stale = ckpt.snapshot_path(d, 40)
    stale.write_bytes(b"from the interrupted run")
    run = training._Run(d, tiny, {**manifest, "env_steps": 20}, None, progress=False)
    run.close()
    assert not stale.exists() and ckpt.snapshot_path(d, 20).exists()
    assert run.snapshot_due == {40} and set(run.snapshots) == {"20"}


def test_a_resume_without_its_replay_buffer_is_refused_unless_asked_and_then_recorded(tmp_path, tiny):
    from ste_bench.agents.pc_dqn import PCDQN

    d = PCDQN().learn("env1", "tiny", tmp_path, seed=0, progress=False)
    manifest = json.loads((d / ckpt.MANIFEST_NAME).read_text())
    (d / ckpt.MANIFEST_NAME).write_text(json.dumps({**manifest, "status": "interrupted"}))
    assert not (d / ckpt.BUFFER_NAME).exists()  # a finished run drops it; as if lost before the resume
    before = (d / ckpt.MANIFEST_NAME).read_bytes()
    with pytest.raises(ckpt.CheckpointError, match="--resume-empty-buffer"):
        PCDQN().learn("env1", "tiny", tmp_path, seed=0, progress=False)
    assert (d / ckpt.MANIFEST_NAME).read_bytes() == before  # the refusal changed nothing
    PCDQN().learn("env1", "tiny", tmp_path, seed=0, progress=False, empty_buffer=True)
    resumed = json.loads((d / ckpt.MANIFEST_NAME).read_text())
    assert resumed["status"] == "complete" and resumed[ckpt.BUFFER_LOST_KEY] == [manifest["env_steps"]]
