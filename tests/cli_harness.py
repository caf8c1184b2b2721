"""Run the ``ste-bench`` CLI as a user would (a subprocess) and check that files on disk are unchanged.

``run_cli`` returns ``CliResult`` (exit code, stdout, stderr); ``snapshot(path)`` maps every file below
``path`` to its sha256, so ``assert snapshot(d) == before`` proves a failed command touched nothing.
``one_error_line(result)`` asserts the error contract: exactly one stderr line starting with
``ste-bench: error:`` and no traceback.  ``rows_without_timings(folder)`` reads a results folder's rows
without the timing columns (the only ones that differ between runs), for comparing two runs.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from ste_bench.runner import records
from ste_bench.runner.episode import TIMING_COLUMNS

ROOT = Path(__file__).resolve().parents[1]

#: A 20 m x 20 m env with short episodes and a 100-particle filter: a whole CLI run takes a fraction of a
#: second.  Pair it with ``--seed`` (it has no frozen scenarios).
TINY_TOML = """\
name = "tiny"
version = 1
[area]
x = [0.0, 20.0]
y = [0.0, 20.0]
[episode]
step_length = 2.0
max_steps = 8
success_radius = 1.0
[start]
[source]
[ranges]
q = [500.0, 3000.0]
tau = [100.0, 1500.0]
D = [1.0, 15.0]
V = [0.0, 5.0]
chi_deg = [0.0, 360.0]
[sensor]
sigma_env = 0.4
beta = 0.25
[filter]
n_particles = 100
q_prior = [0.0, 5000.0]
convergence_metric = "position_std_m"
convergence_threshold = 0.1
"""


@dataclass(frozen=True)
class CliResult:
    rc: int
    out: str
    err: str


def run_cli(args: list[str], cwd: str | Path, timeout: float = 120, env: dict | None = None,
            stdin: str | None = None) -> CliResult:
    """``python -m ste_bench.cli ARGS`` in ``cwd`` with the repo on PYTHONPATH (for tests.planners_for_tests)."""
    full_env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
                "STE_BENCH_DEBUG": ""}
    full_env.update(env or {})
    p = subprocess.run([sys.executable, "-m", "ste_bench.cli", *args], cwd=cwd, capture_output=True, text=True,
                       timeout=timeout, env=full_env, input=stdin)
    return CliResult(p.returncode, p.stdout, p.stderr)


def snapshot(path: str | Path) -> dict[str, str]:
    """relative path -> sha256 of every file below ``path`` (empty when it does not exist)."""
    base = Path(path)
    if not base.exists():
        return {}
    return {str(p.relative_to(base)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(base.rglob("*")) if p.is_file()}


def one_error_line(result: CliResult, *must_contain: str) -> str:
    """Assert a non-zero exit with exactly one ``ste-bench: error:`` line on stderr and no traceback;
    returns the line.  Each of ``must_contain`` must appear in it."""
    assert result.rc != 0, f"expected failure, got rc 0\nstdout: {result.out}\nstderr: {result.err}"
    lines = [ln for ln in result.err.strip().splitlines() if ln.strip()]
    assert "Traceback" not in result.err, result.err
    assert len(lines) == 1 and lines[0].startswith("ste-bench: error: "), result.err
    for text in must_contain:
        assert text in lines[0], f"{text!r} not in {lines[0]!r}"
    return lines[0]


def rows_without_timings(folder: str | Path):
    """The rows of a results folder (a DataFrame) without the timing columns."""
    return records.load_results(folder).drop(columns=list(TIMING_COLUMNS))


def run_on_small_disk(disk: Path, size: str, cmd: list[str], copy_to: Path, timeout: int = 300):
    """``cmd`` with its cwd ``disk`` on a tmpfs of ``size`` (e.g. "64k"), mounted in a private mount
    namespace (``unshare -m``, as root), so it meets a real full disk (ENOSPC); what the tmpfs held at the
    end is copied to ``copy_to`` (the mount is gone with the namespace).  Skips where no namespace can be
    made."""
    script = ('mount -t tmpfs -o size="$1" tmpfs "$0" && cd "$0" && shift && "$@"; rc=$?; '
              'cp -a "$0"/. "$COPY_TO"/; exit $rc')
    probe = subprocess.run(["unshare", "-m", "sh", "-c", 'mount -t tmpfs -o size=4k tmpfs "$0"', str(disk)],
                           capture_output=True)
    if os.geteuid() != 0 or probe.returncode != 0:
        pytest.skip("needs root and mount namespaces to give a command a small real disk")
    copy_to.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "COPY_TO": str(copy_to)}
    return subprocess.run(["unshare", "-m", "sh", "-c", script, str(disk), size, *cmd], capture_output=True,
                          text=True, timeout=timeout, env=env)
