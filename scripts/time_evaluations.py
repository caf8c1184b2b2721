"""Time whole evaluations: each `ste-bench run` below, as a whole process, several times into a fresh folder.

Writes ``results/baselines_timing.tsv`` (one line per command: the median, min and max wall time of the
runs, the run count, the git commit; with ``--only``, the other commands' lines stay as they were) and
prints the lines it timed.  Every run starts from an empty results folder, so
it scores all its scenarios; the Numba cache is warm (run any evaluation once before).  Run it on a quiet
machine: a second job sharing the cores stretches every figure.

    .venv/bin/python scripts/time_evaluations.py [--runs 3] [--only infotaxis:env1 ...]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
#: (label, planner, env, extra arguments): the whole-evaluation figures of docs/performance.md.
COMMANDS = [
    ("infotaxis:env1", "infotaxis", "env1", []),
    ("infotaxis:env2", "infotaxis", "env2", []),
    ("infotaxis:real_a", "infotaxis", "real_a", []),
    ("infotaxis:real_b", "infotaxis", "real_b", []),
    ("entrotaxis:env1", "entrotaxis", "env1", []),
    ("entrotaxis:env2", "entrotaxis", "env2", []),
    ("entrotaxis:real_a", "entrotaxis", "real_a", []),
    ("entrotaxis:real_b", "entrotaxis", "real_b", []),
    ("cig_rl:env1", "cig_rl", "env1", ["--checkpoint", "results/train/env1/cig_rl/short-seed0"]),
    ("cig_rl:env2", "cig_rl", "env2", ["--checkpoint", "results/train/env2/cig_rl/short-seed0"]),
]


def time_once(planner: str, env: str, extra: list[str], workers: int) -> float:
    out = Path(tempfile.mkdtemp(prefix="ste-time-"))
    try:
        cmd = [str(BIN / "ste-bench"), "run", "--agent", planner, "--env", env, "--workers", str(workers),
               "--out", str(out), "--no-progress", *extra]
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL,
                       env={**os.environ, "NUMBA_NUM_THREADS": "1"})
        return time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3, help="timed runs per command (default 3)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes per evaluation (default 2)")
    ap.add_argument("--only", action="append", default=[], help="a label such as infotaxis:env1 (repeatable)")
    ap.add_argument("--out", default=str(ROOT / "results" / "baselines_timing.tsv"))
    args = ap.parse_args(argv)
    commit = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip() or "unknown"
    chosen = [c for c in COMMANDS if not args.only or c[0] in args.only]
    header = "planner\tenv\tworkers\tepisodes\truns\twall_median_s\twall_min_s\twall_max_s\tcommit"
    # The lines of commands not timed now stay as they were (each names the commit it was timed at).
    out = Path(args.out)
    kept = {}
    if out.exists():
        for line in out.read_text().splitlines()[1:]:
            kept[tuple(line.split("\t")[:2])] = line
    for _label, planner, env, extra in chosen:
        walls = [time_once(planner, env, extra, args.workers) for _ in range(args.runs)]
        kept[(planner, env)] = (f"{planner}\t{env}\t{args.workers}\t1000\t{len(walls)}\t{statistics.median(walls):.1f}"
                                f"\t{min(walls):.1f}\t{max(walls):.1f}\t{commit}")
        print(kept[(planner, env)], flush=True)
    order = [(p, e) for _, p, e, _ in COMMANDS]
    rows = sorted(kept, key=lambda k: order.index(k) if k in order else len(order))
    out.write_text("\n".join([header, *(kept[k] for k in rows)]) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
