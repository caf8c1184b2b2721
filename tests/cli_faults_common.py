"""Shared pieces of the CLI fault tests (``test_cli_faults.py``, ``test_cli_faults_disk.py``): a fast env1
(frozen scenarios, a small filter, short episodes) and the planners of ``tests.planners_for_tests``.
Two files so that the default run's two xdist workers (``--dist loadfile``) share them."""

from __future__ import annotations

from .cli_harness import run_cli

# env1's frozen scenarios with a small filter and short episodes: each episode takes milliseconds.
FAST = ["--env", "1", "--env-set", "n_particles=150", "--env-set", "max_steps=12", "--no-progress"]
T = "tests.planners_for_tests:"


def run_fast(args, cwd, **kw):
    """``ste-bench run ARGS`` on the fast env1."""
    return run_cli(["run", *args, *FAST], cwd, **kw)

