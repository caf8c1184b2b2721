"""Faults that used to leave processes or state behind: workers that outlive a
killed parent, a planner calling ``sys.exit``, a read-only episodes.csv, two identical sweeps at once.
Each asserts the one stderr line (naming the file or field) and that nothing is left "running"."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ste_bench.runner import records

from .cli_faults_common import FAST, T, run_fast
from .cli_harness import ROOT, CliResult, one_error_line, run_cli, snapshot


def _children(pid: int) -> list[int]:
    """The live child processes of ``pid`` (Linux ``/proc``)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        fields = text[text.rindex(")") + 2:].split()  # after "pid (comm) ": state, ppid, ...
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    """True while ``pid`` exists and is not a zombie (a dead orphan that init has not reaped yet)."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return text[text.rindex(")") + 2:].split()[0] != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads the process table from /proc")
def test_workers_and_the_resource_tracker_exit_within_seconds_of_a_kill_9_of_the_parent(tmp_path):
    args = ["run", "--agent", T + "SlowCircler", "--config", "sleep_s=0.005", "--episodes", "400", "--workers", "2",
            "--out", "R", *FAST]
    proc = subprocess.Popen([sys.executable, "-m", "ste_bench.cli", *args], cwd=tmp_path,
                            env={**os.environ, "PYTHONPATH": str(ROOT)}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    csv_path = tmp_path / "R" / "env1" / "slow_circler" / records.CSV_NAME
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and not (csv_path.exists() and csv_path.read_text().count("\n") >= 3):
        time.sleep(0.05)
    children = _children(proc.pid)
    still_running = proc.poll() is None
    proc.kill()
    proc.wait(timeout=30)
    assert still_running, "the run ended before it was killed; the test proves nothing"
    assert len(children) >= 3, f"expected 2 workers and the resource tracker, found {children}"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 10 and any(_alive(p) for p in children):
        time.sleep(0.1)
    left = [p for p in children if _alive(p)]
    for p in left:  # never leave them running, whatever the outcome
        os.kill(p, signal.SIGKILL)
    assert not left, f"processes of the killed run still alive after 10 s: {left}"


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_planner_calling_sys_exit_is_a_planner_failure_in_one_line(tmp_path, workers):
    res = run_fast(["--agent", T + "ExitsInAct", "--episodes", "4", "--workers", workers, "--out", "R"], tmp_path,
                   timeout=90)
    line = one_error_line(res, "called sys.exit(3)", "scenario 0", "ExitsInAct")
    assert res.rc == 1 and "died" not in line, line
    d = tmp_path / "R" / "env1" / "exits_in_act"
    assert [r["status"] for r in records.read_manifest(d)["runs"]] == ["failed"]


def _run_with_read_only_file(cwd: Path, path: Path, args: list[str]) -> subprocess.CompletedProcess:
    """The CLI in ``cwd`` with the one file ``path`` read-only.  Root ignores file modes, so as root the
    file is bind-mounted read-only onto itself in a private mount namespace (``unshare -m``)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "STE_BENCH_DEBUG": ""}
    cmd = [sys.executable, "-m", "ste_bench.cli", *args]
    if os.geteuid() != 0:
        path.chmod(0o444)
        try:
            return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=120, env=env)
        finally:
            path.chmod(0o644)
    script = 'mount --bind "$0" "$0" && mount -o remount,bind,ro "$0" && exec "$@"'
    probe = subprocess.run(["unshare", "-m", "sh", "-c", script, str(path), "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip("running as root without mount namespaces: cannot make a file read-only for root")
    return subprocess.run(["unshare", "-m", "sh", "-c", script, str(path), *cmd], cwd=cwd, capture_output=True,
                          text=True, timeout=120, env=env)


def test_a_read_only_episodes_csv_is_one_line_naming_it_and_leaves_no_run_running(tmp_path):
    assert run_fast(["--agent", T + "Circler", "--episodes", "2", "--out", "R"], tmp_path).rc == 0
    d = tmp_path / "R" / "env1" / "circler"
    before = snapshot(d)
    p = _run_with_read_only_file(tmp_path, d / records.CSV_NAME,
                                 ["run", "--agent", T + "Circler", "--episodes", "4", "--out", "R", *FAST])
    res = CliResult(p.returncode, p.stdout, p.stderr)
    line = one_error_line(res, records.CSV_NAME, "cannot read or write")
    assert res.rc == 2 and ("Read-only file system" in line or "Permission denied" in line), line
    assert snapshot(d) == before, "the refused run changed the folder (a run record left behind?)"
    assert [r["status"] for r in records.read_manifest(d)["runs"]] == ["complete"]


# ----------------------------------------------------------------------------- one writer per sweep

SLOW_SPEC = """\
[defaults]
envs = ["env1"]
episodes = 400
out = "R"
env_set = { n_particles = 150, max_steps = 12 }
[[cells]]
planner = "tests.planners_for_tests:SlowCircler"
config = { sleep_s = 0.005 }
"""


def test_a_second_identical_sweep_is_refused_in_one_line_and_changes_nothing(tmp_path):
    (tmp_path / "s.toml").write_text(SLOW_SPEC)
    (tmp_path / "copy.toml").write_text(SLOW_SPEC)  # the same sweep from another file
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    first = subprocess.Popen([sys.executable, "-m", "ste_bench.cli", "sweep", "--spec", "s.toml", "--no-progress"],
                             cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    d = tmp_path / "R" / "env1" / "slow_circler"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and not ((d / records.CSV_NAME).exists()
                                               and (d / records.CSV_NAME).read_text().count("\n") >= 3):
        time.sleep(0.05)
    seconds = [run_cli(["sweep", "--spec", name, "--no-progress"], tmp_path) for name in ("s.toml", "copy.toml")]
    still_running = first.poll() is None
    first.send_signal(signal.SIGTERM)
    first.communicate(timeout=60)
    assert still_running, "the first sweep ended before the second started; the test proves nothing"
    for second in seconds:
        line = one_error_line(second, "another ste-bench sweep of the cells of", ".ste-bench-sweep-")
        assert second.rc == 2 and second.out == "", line  # refused before its plan
    assert [r["status"] for r in records.read_manifest(d)["runs"]] == ["terminated"]  # no record of the second
    ids = records.load_results(d)["scenario_id"].tolist()
    assert ids == list(range(len(ids)))


# ----------------------------------------------------------------------------- a Ray node lost mid-run

def _named_children(pid: int, name: str) -> list[int]:
    return [c for c in _children(pid) if Path(f"/proc/{c}/comm").read_text().strip() == name]


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads the process table from /proc")
def test_a_ray_node_killed_mid_run_ends_in_our_line_and_a_failed_run_record(tmp_path):
    """The local Ray's node (its raylet) killed while chunks run.  Two endings, both measured here:
    Ray raises in the driver (LocalRayletDiedError), and the run ends with ste-bench's one line and the
    run record "failed"; or Ray's core worker ends the driver process itself (exit code 1, only Ray's
    own lines, "Failed to push error to driver"), before Python can say anything, and the record stays
    "running" until the folder is next opened, which stamps it "interrupted".  Either way the rows so
    far are kept and no traceback is printed.  (A node of a multi-machine cluster is not tested here:
    no cluster on one machine.)"""
    args = ["run", "--agent", T + "SlowCircler", "--config", "sleep_s=0.005", "--episodes", "400", "--workers", "2",
            "--backend", "ray", "--out", "R", *FAST]
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}  # a private local Ray
    proc = subprocess.Popen([sys.executable, "-m", "ste_bench.cli", *args], cwd=tmp_path,
                            env={**env, "PYTHONPATH": str(ROOT)}, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    d = tmp_path / "R" / "env1" / "slow_circler"
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline and not ((d / records.CSV_NAME).exists()
                                               and (d / records.CSV_NAME).read_text().count("\n") >= 5):
        time.sleep(0.1)
    raylets = _named_children(proc.pid, "raylet")
    assert raylets and proc.poll() is None, "no running local Ray to kill; the test proves nothing"
    os.kill(raylets[0], signal.SIGKILL)
    out, err = proc.communicate(timeout=180)
    assert proc.returncode == 1 and "Traceback" not in err, err
    statuses = [r["status"] for r in records.read_manifest(d)["runs"]]
    if "ste-bench:" in err:
        # Ray's C++ core worker logs from its own threads, before ours and sometimes after or inside it,
        # so the check is that our one error is there, once.
        assert err.count("ste-bench: error: Ray lost the task's worker or node") == 1, err
        assert err.count("ste-bench:") == 1, err
        assert statuses == ["failed"]
    else:
        assert statuses == ["running"], err
        n = len(records.load_results(d))
        again = subprocess.run([sys.executable, "-m", "ste_bench.cli", *args[:5], "--episodes", "1", "--workers", "1",
                                "--out", "R", *FAST], cwd=tmp_path, env={**env, "PYTHONPATH": str(ROOT)},
                               capture_output=True, text=True)
        assert again.returncode == 0, again.stderr
        assert [r["status"] for r in records.read_manifest(d)["runs"]] == ["interrupted", "complete"]
        assert len(records.load_results(d)) == n
    assert records.load_results(d)["scenario_id"].tolist() == list(range(len(records.load_results(d))))
