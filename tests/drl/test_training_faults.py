"""Faults against `ste-bench train`: a second writer into one training folder,
a full disk, a corrupt replay buffer and a symlinked log on resume.  Each asserts the exit code, the one
stderr line naming the file, that no temporary file is left and that the manifest is not left "running".

The resumed folder is a copy of the committed CIG-RL env1 ``short`` checkpoint marked "running" (as an
interrupted training leaves it), so no test trains to get one.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ste_bench.agents.cig_rl import CIGRL
from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common.binding import training_binding
from ste_bench.agents.common.profiles import get_profile
from ste_bench.agents.common.training import training_lock
from ste_bench.cli import main
from ste_bench.envs import load_env

from ..cli_harness import run_on_small_disk

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "results" / "train" / "env1" / "cig_rl" / "short-seed0"
LOCK = ".ste-bench.lock"


def _interrupted_copy(out: Path) -> Path:
    """``out/train/env1/cig_rl/short-seed0``: the committed checkpoint, its manifest "running" and bound
    to today's default config (the committed one was trained before the training protocol, whose
    boundary rule the default config now names), so ``train`` resumes it as an interrupted training."""
    assert (COMMITTED / ckpt.MODEL_NAME).is_file(), f"the committed checkpoint {COMMITTED} is missing"
    d = out / "train" / "env1" / "cig_rl" / "short-seed0"
    d.parent.mkdir(parents=True)
    shutil.copytree(COMMITTED, d)
    m = json.loads((d / ckpt.MANIFEST_NAME).read_text())
    today = training_binding(CIGRL(), load_env("env1"), get_profile("short"), 0)
    (d / ckpt.MANIFEST_NAME).write_text(json.dumps({**m, **today, "status": "running"}))
    return d


def _files(d: Path) -> dict[str, bytes]:
    """The folder's own files (its curve/ and snapshots/ folders are the scorer's and the trainer's)."""
    return {p.name: p.read_bytes() for p in d.iterdir() if p.name != LOCK and p.is_file()}


def _train(out: Path, capsys, profile: str = "short") -> tuple[int, list[str]]:
    rc = main(["train", "--agent", "cig_rl", "--env", "1", "--profile", profile, "--out", str(out), "--no-progress"])
    return rc, capsys.readouterr().err.strip().splitlines()


# ----------------------------------------------------------------------------- one writer per training folder

def test_a_second_training_into_a_held_folder_is_refused_in_one_line_and_changes_nothing(tmp_path, capsys):
    d = _interrupted_copy(tmp_path / "out")
    before = _files(d)
    with training_lock(d):  # another `ste-bench train` holding the folder (another open file: refused too)
        rc, err = _train(tmp_path / "out", capsys)
    assert rc == 2 and len(err) == 1, err
    assert "another ste-bench train is writing into" in err[0] and str(d) in err[0]
    assert _files(d) == before
    # A fresh folder held from its first moment: refused before anything is written into it.
    fresh = tmp_path / "fresh" / "train" / "env1" / "cig_rl" / "smoke-seed0"
    fresh.mkdir(parents=True)
    with training_lock(fresh):
        rc, err = _train(tmp_path / "fresh", capsys, profile="smoke")
    assert rc == 2 and len(err) == 1 and "another ste-bench train is writing into" in err[0], err
    assert [p.name for p in fresh.iterdir()] == [LOCK]


@pytest.mark.slow
def test_two_trainings_started_together_train_once(tmp_path):
    """Two `ste-bench train` into one folder as a user starts them: the second is refused while the
    first holds the folder, and the first's log has each episode once (slow: a ``short`` training,
    stopped by SIGTERM once the second was refused, so the overlap does not hang on timing)."""
    cmd = [sys.executable, "-m", "ste_bench.cli", "train", "--agent", "cig_rl", "--env", "1", "--profile", "short",
           "--out", "out", "--no-progress"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    first = subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    d = tmp_path / "out" / "train" / "env1" / "cig_rl" / "short-seed0"
    log = d / ckpt.LOG_NAME
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and first.poll() is None and not (
            log.exists() and len(log.read_text().splitlines()) > 2):  # a header and two episodes
        time.sleep(0.1)
    try:
        second = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        still_running = first.poll() is None
    finally:
        first.send_signal(signal.SIGTERM)
        out, err = first.communicate(timeout=300)
    assert still_running, f"the first training ended before the second was refused: {err}"
    assert first.returncode == 143 and "terminated" in err, (first.returncode, err)
    lines = second.stderr.strip().splitlines()
    assert second.returncode == 2 and len(lines) == 1 and "another ste-bench train is writing" in lines[0], lines
    m = ckpt.read_manifest(d)
    rows = log.read_text().splitlines()[1:]
    assert m["status"] == "interrupted" and len(rows) >= 2
    assert [int(r.split(",")[0]) for r in rows] == list(range(1, len(rows) + 1))


# ----------------------------------------------------------------------------- a full disk

def _fsize_limit(n: int):
    def pre():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # get EFBIG instead of being killed
        resource.setrlimit(resource.RLIMIT_FSIZE, (n, n))
    return pre


def test_training_on_a_full_disk_names_the_file_leaves_no_temporary_file_and_no_running_manifest(tmp_path):
    """A file size limit stands in for a full disk: the manifest and the log fit, model.zip does not."""
    p = subprocess.run([sys.executable, "-m", "ste_bench.cli", "train", "--agent", "cig_rl", "--env", "1",
                        "--profile", "smoke", "--out", "out", "--no-progress"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)},
                       preexec_fn=_fsize_limit(64_000))
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and "Traceback" not in p.stderr and len(lines) == 1, p.stderr
    d = tmp_path / "out" / "train" / "env1" / "cig_rl" / "smoke-seed0"
    assert f"{d.relative_to(tmp_path) / ckpt.MODEL_NAME}:" in lines[0] and "File too large" in lines[0], lines[0]
    assert not [f for f in d.iterdir() if ".tmp" in f.name], sorted(f.name for f in d.iterdir())
    m = ckpt.read_manifest(d)
    assert m["status"] == "failed" and "File too large" in m["note"] and not (d / ckpt.MODEL_NAME).exists()


# ----------------------------------------------------------------------------- resuming a damaged folder

def test_a_corrupt_replay_buffer_on_resume_is_one_line_naming_it_and_changes_nothing(tmp_path, capsys):
    d = _interrupted_copy(tmp_path / "out")
    (d / ckpt.BUFFER_NAME).write_bytes(b"\x80\x05not a pickle at all")
    before = _files(d)
    rc, err = _train(tmp_path / "out", capsys)
    assert rc == 2 and len(err) == 1, err
    assert f"{d / ckpt.BUFFER_NAME} cannot be read" in err[0] and "delete it" in err[0]
    assert _files(d) == before


def test_a_symlinked_training_log_is_refused_first_with_no_warning_and_changes_nothing(tmp_path, capsys):
    d = _interrupted_copy(tmp_path / "out")
    elsewhere = tmp_path / "elsewhere.csv"
    (d / ckpt.LOG_NAME).rename(elsewhere)
    (d / ckpt.LOG_NAME).symlink_to(elsewhere)
    before, log_before = _files(d), elsewhere.read_bytes()
    rc, err = _train(tmp_path / "out", capsys)
    assert rc == 2 and len(err) == 1, err  # no warning about the replay buffer before it
    assert f"{d / ckpt.LOG_NAME} is a symbolic link" in err[0]
    assert _files(d) == before and elsewhere.read_bytes() == log_before


def test_resuming_says_it_trusts_the_replay_buffer(tmp_path, capsys):
    """A readable replay buffer is loaded (a pickle) with a one-line warning that resuming trusts the
    folder; here the training is already at its budget, so it only saves the complete checkpoint."""
    d = _interrupted_copy(tmp_path / "out")
    from stable_baselines3.common.buffers import ReplayBuffer

    from ste_bench.agents.cig_rl import CIGRL

    planner = CIGRL(checkpoint=d)
    objects = planner.checkpoint_objects()
    buf = ReplayBuffer(10, objects["observation_space"], objects["action_space"], device="cpu")
    import pickle

    (d / ckpt.BUFFER_NAME).write_bytes(pickle.dumps(buf))
    rc, err = _train(tmp_path / "out", capsys)
    assert rc == 0, err
    assert any("resume only a training folder you trust" in line for line in err), err
    assert ckpt.read_manifest(d)["status"] == "complete" and not (d / ckpt.BUFFER_NAME).exists()


def test_a_training_that_fills_the_disk_ends_failed_not_running(tmp_path):
    """A real full disk (a 128 KiB tmpfs): the first checkpoint does not fit; the manifest still says
    "failed" (written with the space reserved for that stamp), and no reserve or temporary file is left."""
    disk, after = tmp_path / "disk", tmp_path / "after"
    disk.mkdir()
    cmd = [sys.executable, "-m", "ste_bench.cli", "train", "--agent", "pc_dqn", "--env", "1", "--profile", "smoke",
           "--out", "out", "--no-progress"]
    p = run_on_small_disk(disk, "128k", cmd, after, timeout=600)
    lines = p.stderr.strip().splitlines()
    assert p.returncode != 0 and "Traceback" not in p.stderr and len(lines) == 1, p.stderr
    d = after / "out" / "train" / "env1" / "pc_dqn" / "smoke-seed0"
    m = ckpt.read_manifest(d)
    assert m["status"] == "failed" and "No space left on device" in m["note"], m
    assert not [f.name for f in d.iterdir() if ".tmp" in f.name or f.name.endswith(".reserve")]
