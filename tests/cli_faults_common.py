"""Shared pieces of the CLI fault tests (``test_cli_faults.py``, ``test_cli_faults_disk.py``): a fast env1
(frozen scenarios, a small filter, short episodes), the one-error-line check and rows without timings.
Two files so that the default run's two xdist workers (``--dist loadfile``) share them."""

from __future__ import annotations

from pathlib import Path

from ste_bench.runner import records
from ste_bench.runner.episode import TIMING_COLUMNS

from .cli_harness import run_cli

# env1's frozen scenarios with a small filter and short episodes: each episode takes milliseconds.
FAST = ["--env", "1", "--env-set", "n_particles=150", "--env-set", "max_steps=12", "--no-progress"]
T = "tests.planners_for_tests:"


def run_fast(args, cwd, **kw):
    """``ste-bench run ARGS`` on the fast env1."""
    return run_cli(["run", *args, *FAST], cwd, **kw)


def error_line(res) -> str:
    """The single ``ste-bench: error:`` line of a failed command (asserts there is exactly one, no traceback)."""
    assert "Traceback" not in res.err, res.err
    lines = [ln for ln in res.err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("ste-bench: error: "), res.err
    return lines[0]


def rows(d: Path):
    """A results folder's rows without the timing columns (those differ run to run)."""
    return records.load_results(d).drop(columns=list(TIMING_COLUMNS))

