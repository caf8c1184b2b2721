"""Faults against `ste-bench run` as a user meets them, second half: a read-only or full disk,
unsafe variant names, `summary | head`, a checkpoint from another env, `compare` of large runs.  Each
asserts the exit code, the one stderr line, and that the files already on disk are unchanged."""

from __future__ import annotations

import json
import os
import resource
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from ste_bench import load_env
from ste_bench.runner import records

from .cli_faults_common import FAST, T, run_fast
from .cli_harness import ROOT, one_error_line, run_cli, run_on_small_disk, snapshot


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A results root with 4 Circler rows, made once; tests copy or snapshot it."""
    root = tmp_path_factory.mktemp("made")
    res = run_fast(["--agent", T + "Circler", "--episodes", "4", "--out", "R"], root)
    assert res.rc == 0, res.err
    return root


# ----------------------------------------------------------------------------- read-only and full disks

def _run_on_read_only(root: Path, args: list[str]) -> subprocess.CompletedProcess:
    """The CLI in ``root`` with ``root`` read-only.  Root ignores file modes, so as root the folder is
    bind-mounted read-only in a private mount namespace (``unshare -m``); otherwise chmod does it."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "ste_bench.cli", *args]
    if os.geteuid() != 0:
        for p in [root, *root.rglob("*")]:
            p.chmod(0o555 if p.is_dir() else 0o444)
        try:
            return subprocess.run(cmd, cwd=root, capture_output=True, text=True, timeout=120, env=env)
        finally:
            for p in [root, *root.rglob("*")]:
                p.chmod(0o755 if p.is_dir() else 0o644)
    script = 'mount --bind "$0" "$0" && mount -o remount,bind,ro "$0" && cd "$0" && exec "$@"'
    probe = subprocess.run(["unshare", "-m", "sh", "-c", script, str(root), "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip("running as root without mount namespaces: cannot make a folder read-only for root")
    return subprocess.run(["unshare", "-m", "sh", "-c", script, str(root), *cmd], capture_output=True, text=True,
                          timeout=120, env=env)


def test_read_only_results_one_line_and_nothing_changed(made, tmp_path):
    root = tmp_path / "ro"
    shutil.copytree(made / "R", root / "R")
    before = snapshot(root)
    # Nothing new to run: answered from the rows, nothing written, exit 0.
    same = _run_on_read_only(root, ["run", "--agent", T + "Circler", "--episodes", "4", "--out", "R", *FAST])
    assert same.returncode == 0, same.stderr
    more = _run_on_read_only(root, ["run", "--agent", T + "Circler", "--episodes", "6", "--out", "R", *FAST])
    fresh = _run_on_read_only(root, ["run", "--agent", T + "GoWest", "--episodes", "2", "--out", "R", *FAST])
    for res in (more, fresh):
        assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and "cannot read or write" in lines[0], res.stderr
        assert "Read-only file system" in lines[0] or "Permission denied" in lines[0]
    assert snapshot(root) == before


def _fsize_limit(n: int):
    def pre():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # get EFBIG instead of being killed
        resource.setrlimit(resource.RLIMIT_FSIZE, (n, n))
    return pre


def test_full_disk_one_line_no_temporary_file_and_nothing_changed(made, tmp_path):
    shutil.copytree(made / "R", tmp_path / "R")
    d = tmp_path / "R" / "env1" / "circler"
    before = snapshot(tmp_path / "R")
    limit = (d / records.MANIFEST_NAME).stat().st_size + 16  # the manifest with one more run does not fit
    p = subprocess.run([sys.executable, "-m", "ste_bench.cli", "run", "--agent", T + "Circler", "--episodes", "6",
                        "--out", "R", *FAST], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": str(ROOT)}, preexec_fn=_fsize_limit(limit))
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "manifest.json" in lines[0] and "File too large" in lines[0]
    assert snapshot(tmp_path / "R") == before
    assert not list((tmp_path / "R").rglob("*.tmp"))


# ----------------------------------------------------------------------------- names, pipes, checkpoints

@pytest.mark.parametrize("variant", ["../../escape", "", "a/b", ".hidden", "x y"])
def test_unsafe_variant_is_refused_and_nothing_is_written(tmp_path, variant):
    res = run_fast(["--agent", T + "GoWest", "--episodes", "1", "--variant", variant, "--out", "R"], tmp_path)
    line = one_error_line(res)
    assert res.rc == 2 and "variant" in line and "safe name" in line
    assert not any(tmp_path.iterdir())


def test_summary_into_a_closed_pipe_is_quiet(made):
    proc = subprocess.Popen([sys.executable, "-m", "ste_bench.cli", "summary", "R"], cwd=made,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    proc.stdout.close()  # the reader is gone before the first line (like `| head -0`)
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert proc.returncode == 141 and err == "", err


def _fake_checkpoint(path: Path, env_name: str) -> Path:
    path.mkdir(parents=True)
    (path / "model.zip").write_bytes(b"not a model")
    (path / "manifest.json").write_text(json.dumps({"schema": 1, "agent": "cig_rl", "variant": "default",
                                                    "seed": 0, "profile": {"name": "smoke"},
                                                    "env": {"name": env_name}}))
    return path


def test_checkpoint_from_another_env_is_refused_unless_allowed(tmp_path):
    ckpt = _fake_checkpoint(tmp_path / "ckpt", "env2")
    res = run_fast(["--agent", "cig_rl", "--checkpoint", str(ckpt), "--episodes", "1", "--out", "R"], tmp_path)
    line = one_error_line(res)
    assert res.rc == 2 and "trained on env2, not env1" in line and "--allow-other-env" in line
    assert not (tmp_path / "R").exists()


@pytest.mark.slow
def test_allowed_other_env_checkpoint_names_the_training_env(tmp_path):
    """The allowed path end to end (slow: ~10 s, most of it torch, SB3 and a SAC checkpoint loading)."""
    ckpt = ROOT / "results" / "train" / "env2" / "cig_rl" / "short-seed0"
    assert (ckpt / "model.zip").is_file(), f"the committed checkpoint {ckpt} is missing from this checkout"
    res = run_fast(["--agent", "cig_rl", "--checkpoint", str(ckpt), "--allow-other-env", "--episodes", "1",
                    "--out", "R", "--env-set", "max_steps=3"], tmp_path)
    assert res.rc == 0, res.err
    assert (tmp_path / "R" / "env1" / "cig_rl__short-trained_env2" / records.CSV_NAME).exists()


def test_compare_of_two_large_runs_gives_a_finite_exact_p(tmp_path):
    """2,000 paired episodes with 1,100 discordant pairs: 2**1100 overflowed the old McNemar code."""
    from ste_bench.runner.rows import format_row

    env = load_env("env1")

    def write(name, success):
        d = tmp_path / name
        d.mkdir()
        (d / records.MANIFEST_NAME).write_text(json.dumps({"config": {"scenarios": {"kind": "frozen"}}, "runs": []}))
        lines = [records.HEADER_LINE]
        for i, ok in enumerate(success):
            lines.append(format_row({
                "planner": name, "env": "env1", "env_version": env.version, "variant": "default", "scenario_id": i,
                "episode_seed": i, "success": ok, "converged": ok, "error_m": 0.5, "est_x": 0.0, "est_y": 0.0,
                "steps": 10, "distance_m": 20.0, "reason": "converged" if ok else "max_steps", "final_stat": 0.05,
                "n_resamples": 1, "n_decisions": 10, "decision_time_mean_s": 1e-3, "decision_time_p95_s": 1e-3,
                "decision_time_max_s": 1e-3, "wall_time_s": 0.01}))
        (d / records.CSV_NAME).write_text("".join(lines))

    write("a", [i < 1500 for i in range(2000)])              # A solves 0..1499
    write("c", [i >= 1100 for i in range(2000)])             # C solves 1100..1999: 1,100 + 500 discordant
    res = run_cli(["compare", "a", "c"], tmp_path)
    assert res.rc == 0, res.err
    assert "solved by A only / B only: 1100 / 500" in res.out and "McNemar p = " in res.out
    p = float(res.out.split("McNemar p = ")[1].split(")")[0])
    from scipy.stats import binomtest

    assert p == pytest.approx(binomtest(500, 1600, 0.5).pvalue, rel=1e-2)


def test_a_run_that_fills_the_disk_ends_failed_with_its_rows_counted_and_no_reserve_left(tmp_path):
    """A real full disk (a 96 KiB tmpfs): the rows fill it, the run ends in one line, and its record says
    "failed" with the rows it kept, written with the space reserved for that last stamp."""
    disk, after = tmp_path / "disk", tmp_path / "after"
    disk.mkdir()
    cmd = [sys.executable, "-m", "ste_bench.cli", "run", "--agent", T + "Circler", "--episodes", "1000",
           "--workers", "1", "--out", "R", *FAST]
    p = run_on_small_disk(disk, "96k", cmd, after)
    lines = p.stderr.strip().splitlines()
    assert p.returncode != 0 and "Traceback" not in p.stderr and len(lines) == 1, p.stderr
    assert "episodes.csv" in lines[0] and ("disk full" in lines[0] or "No space left" in lines[0]), lines[0]
    d = after / "R" / "env1" / "circler"
    manifest = json.loads((d / records.MANIFEST_NAME).read_text())
    last = manifest["runs"][-1]
    rows = records.load_results(d)
    assert last["status"] == "failed" and 0 < last["n_new"] == len(rows) < 1000, last
    assert not list(d.glob(".*.reserve")) and not list(d.glob("*.tmp"))
