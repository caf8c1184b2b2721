"""Every committed results folder reproduces under the current code: a few evenly spaced rows of each
folder under results/ are re-run from its manifest (``scripts/check_reproduces.py``) and compared bit for
bit in every non-timing column.  A change that alters rows must re-score the folders it touches
(``scripts/rescore.py``) in the same submission; this test is what makes CI say so."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from .cli_harness import ROOT

ROWS_PER_FOLDER = 2


@pytest.mark.slow
def test_a_sample_of_every_committed_results_folder_reproduces():
    results = ROOT / "results"
    n_folders = sum(1 for _ in results.rglob("episodes.csv"))
    assert n_folders > 100, f"expected the committed results under {results}, found {n_folders} folders"
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    res = subprocess.run([sys.executable, str(ROOT / "scripts" / "check_reproduces.py"), str(results),
                          "--sample", str(ROWS_PER_FOLDER)], capture_output=True, text=True, timeout=1500,
                         env=env, cwd=ROOT)
    problems = [line for line in res.stdout.splitlines() if "DIFFERS" in line or "CANNOT CHECK" in line]
    summary = res.stdout.strip().splitlines()[-1] if res.stdout.strip() else res.stderr[-2000:]
    assert res.returncode == 0 and not problems, (
        f"{summary}\n" + "\n".join(problems[:40]) + "\nre-score what a change altered with scripts/rescore.py")
    compared = int(re.search(r"over (\d+) folders", summary).group(1))
    assert compared >= n_folders // 2, f"only {compared} of {n_folders} folders were compared here: {summary}"
