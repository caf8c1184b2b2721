"""The generated tables of README.md and docs/results.md match the committed results: the numbers a
reader sees there are never typed by hand (``scripts/results_table.py --check`` writes nothing and
exits 1 naming a stale file)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from .cli_harness import ROOT


@pytest.mark.slow
def test_the_generated_results_tables_are_up_to_date():
    res = subprocess.run([sys.executable, str(ROOT / "scripts" / "results_table.py"), "--check"],
                         capture_output=True, text=True, timeout=600, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:] + "\nrun scripts/results_table.py to regenerate"


def test_the_reward_audit_summary_matches_the_committed_audits():
    res = subprocess.run([sys.executable, str(ROOT / "scripts" / "audit_summary.py"), "--check"],
                         capture_output=True, text=True, timeout=120, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert res.returncode == 0, (res.stdout + res.stderr)[-2000:] + "\nrun scripts/audit_summary.py to regenerate"
