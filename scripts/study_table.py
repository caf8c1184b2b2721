"""The table of a controlled study (the CIG-RL study of docs/cig_rl_study.md): one row per arm, each arm a set of results
folders (one per training seed) evaluated on the SAME scenarios (a validation draw, `run --seed S`).

Per arm: SR of each seed, the seed-pooled SR with its two-level interval (`pooled_success_rate`), the
share of episodes ending out of the area, and the paired, seed-pooled difference against the baseline
arm (`paired_pooled_difference`: seeds resampled within each arm, scenarios resampled jointly).

Usage:
    python scripts/study_table.py --baseline default \\
        --arm default=results/validation/env1/cig_rl__short-stoch,results/validation/env1/cig_rl__short-seed1-stoch \\
        --arm grad_every2=DIR1,DIR2 [--same-seeds] [--out docs/table.md]

Only the scenarios present in every folder are used (their number is printed with the table).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ste_bench.report.metrics import paired_pooled_difference, pooled_success_rate
from ste_bench.runner.records import load_results, read_manifest


def _arm(text: str) -> tuple[str, list[Path]]:
    name, sep, folders = text.partition("=")
    if not sep or not name or not folders:
        raise SystemExit(f"--arm {text!r}: expected NAME=FOLDER[,FOLDER...]")
    return name, [Path(f) for f in folders.split(",") if f]


def _load(folder: Path):
    if not (folder / "episodes.csv").exists():
        raise SystemExit(f"{folder}: no episodes.csv (run the evaluation first)")
    source = (read_manifest(folder) or {}).get("config", {}).get("scenarios")
    return load_results(folder).set_index("scenario_id"), source


def build_table(arms: dict[str, list[Path]], baseline: str, same_seeds: bool = False) -> str:
    frames = {name: [_load(f) for f in folders] for name, folders in arms.items()}
    sources = {repr(src) for runs in frames.values() for _, src in runs}
    if len(sources) != 1:
        raise SystemExit(f"the folders were evaluated on different scenario draws ({', '.join(sorted(sources))}); "
                         "a paired table needs one draw")
    shared = sorted(set.intersection(*(set(df.index) for runs in frames.values() for df, _ in runs)))
    if not shared:
        raise SystemExit("the folders share no scenario ids")
    succ = {name: np.array([df.loc[shared, "success"].to_numpy(bool) for df, _ in runs], dtype=float)
            for name, runs in frames.items()}
    pairing = "scenarios and training seeds" if same_seeds else "scenarios"
    lines = [f"Scenarios: {len(shared)} shared, draw {sources.pop()}; intervals 95 %, two-level bootstrap "
             f"(training seeds, then scenarios; the difference pairs {pairing}).", "",
             f"| arm | seeds | SR per seed | SR pooled [95 % CI] | out of area | SR - {baseline} [95 % CI] |",
             "|---|---|---|---|---|---|"]
    for name, runs in frames.items():
        s = succ[name]
        pooled = pooled_success_rate(list(s.astype(bool)))
        out = np.mean([(df.loc[shared, "reason"] == "out_of_area").mean() for df, _ in runs])
        per_seed = ", ".join(f"{100 * row.mean():.1f}" for row in s)
        if name == baseline:
            diff = "(baseline)"
        else:
            d = paired_pooled_difference(s, succ[baseline], same_seeds=same_seeds)
            diff = f"{100 * d.value:+.1f} pp [{100 * d.lo:+.1f}, {100 * d.hi:+.1f}]"
        lines.append(f"| {name} | {len(runs)} | {per_seed} | {100 * pooled.value:.1f} % "
                     f"[{100 * pooled.lo:.1f}, {100 * pooled.hi:.1f}] | {100 * out:.1f} % | {diff} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--arm", action="append", required=True, type=_arm, help="NAME=FOLDER[,FOLDER...]")
    p.add_argument("--baseline", required=True, help="the arm the others are compared with")
    p.add_argument("--same-seeds", action="store_true",
                   help="the k-th folder of every arm is the same checkpoint (arms = evaluation options)")
    p.add_argument("--out", default=None, help="write the Markdown table here (default: print it)")
    args = p.parse_args(argv)
    arms = dict(args.arm)
    if args.baseline not in arms:
        raise SystemExit(f"--baseline {args.baseline!r} is not one of the arms ({', '.join(arms)})")
    table = build_table(arms, args.baseline, args.same_seeds)
    if args.out:
        Path(args.out).write_text(table, encoding="utf-8")
    else:
        sys.stdout.write(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
