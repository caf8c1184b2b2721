"""Measure the fraction of reversing moves of results folders, on replays of their own episodes.

For each folder this rebuilds the env, the scenarios and the planner from the manifest alone (as
``scripts/check_reproduces.py`` does), replays ``--episodes`` of its scenario ids (evenly spaced, the
same ids every time) with the episode trace (``runner/trace.py``), checks that every replayed row equals
the committed one in every compared column (a folder that does not reproduce gets no line), and counts
the consecutive move pairs that reverse (``report/move_stats.py``).  The lines go to
``<root>/move_stats.csv``; a folder's line is replaced, the others are kept.  Table III reads them.

Usage::

    .venv/bin/python scripts/move_stats.py results/env1/infotaxis results/env1/pc_dqn__short
    .venv/bin/python scripts/move_stats.py --table3 results     # every folder Table III can show

Exit status: 0 when every folder got its line, 1 when one did not, 2 on a usage error.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
from pathlib import Path

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, str(Path(__file__).resolve().parent))

from check_reproduces import (  # noqa: E402
    COMPARED,
    CannotRebuild,
    _same,
    env_from_manifest,
    planner_from_manifest,
    read_folder_manifest,
    sample_ids,
    scenarios_by_id,
)

from ste_bench.report.move_stats import MoveStats, read_move_stats, reversal_counts, write_move_stats  # noqa: E402
from ste_bench.runner import records  # noqa: E402
from ste_bench.runner.trace import trace_episode  # noqa: E402


def measure(folder: Path, root: Path, k: int) -> MoveStats:
    """Replay ``k`` episodes of ``folder`` (checked against its rows) and count reversing moves."""
    manifest = read_folder_manifest(folder)  # one line naming the file when it is not a results manifest
    config = manifest["config"]
    env = env_from_manifest(config)
    planner = planner_from_manifest(manifest, env)
    df = records.load_results(folder)
    committed = {int(r["scenario_id"]): r for r in df.to_dict("records")}
    ids = sample_ids(list(committed), k)
    scenarios = scenarios_by_id(env, config["scenarios"], ids)
    reversals, pairs = [], []
    for sid in ids:
        trace = trace_episode(planner, env, scenarios[sid], snapshot_steps=[], variant=config["variant"])
        diff = [c for c in COMPARED if not _same(committed[sid][c], trace.row[c])]
        if diff:
            raise CannotRebuild(f"scenario {sid} does not reproduce its committed row ({', '.join(diff)})")
        r, p = reversal_counts(trace.positions)
        reversals.append(r)
        pairs.append(p)
    sha = hashlib.sha256((folder / records.CSV_NAME).read_bytes()).hexdigest()
    return MoveStats(folder.resolve().relative_to(root.resolve()).as_posix(), sha, tuple(ids), tuple(pairs),
                     tuple(reversals))


def table3_folders(root: Path) -> list[Path]:
    """Every folder Table III can show: the usable folders of env1 and env2 under the default stop rule
    (``report/results_catalog.py``)."""
    from ste_bench.report import tables as T
    from ste_bench.report.results_catalog import scan

    cat = scan(root, T.SIM_ENVS)
    return sorted({root / f.rel for env in T.SIM_ENVS for f in cat.in_env("default", env)})


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="*", help="results folders to measure")
    ap.add_argument("--table3", metavar="ROOT", default=None, help="measure every folder Table III can show")
    ap.add_argument("--root", default="results", help="results root the lines are written under (default results)")
    ap.add_argument("--episodes", type=int, default=100, help="episodes replayed per folder (default 100)")
    args = ap.parse_args(argv)
    root = Path(args.table3 or args.root)
    folders = [Path(f) for f in args.folders] + (table3_folders(root) if args.table3 else [])
    if not folders:
        print("move_stats: name at least one results folder (or --table3 ROOT)", file=sys.stderr)
        return 2
    stats = read_move_stats(root)
    failed = []
    for folder in folders:
        try:
            s = measure(folder, root, args.episodes)
        except (CannotRebuild, records.ResultsError, ValueError, OSError) as err:
            print(f"{folder}: NO LINE: {err}", flush=True)
            failed.append(str(folder))
            continue
        except (KeyError, TypeError, AttributeError) as err:  # a manifest entry of the wrong shape
            print(f"{folder}: NO LINE: {folder / records.MANIFEST_NAME} has a missing or mistyped entry "
                  f"({type(err).__name__}: {err})", flush=True)
            failed.append(str(folder))
            continue
        stats[s.folder] = s
        write_move_stats(root, stats)  # after each folder: an interrupted run keeps what it measured
        print(f"{folder}: {sum(s.reversals)}/{sum(s.pairs)} reversing moves ({s.fraction:.3f}) over "
              f"{len(s.scenario_ids)} episodes", flush=True)
    print(f"move_stats: {len(folders) - len(failed)} of {len(folders)} folders measured"
          + (f"; not measured: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
