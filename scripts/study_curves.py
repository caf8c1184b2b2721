"""Training curves of the CIG-RL study (docs/cig_rl_study.md): the training-branch SR (converged within
the 3 m training radius, rolling 50 episodes) of the chosen arms against env steps, one line per arm
(mean over its seeds, band min-max), one panel per env.  Reads the committed training logs only.

Usage:
    python scripts/study_curves.py [--results results] [--out docs/figures/cig_rl_study_training_sr]
        [--agents cig_rl,cig_rl__imitate1,...]
"""

from __future__ import annotations

import argparse

from ste_bench.report.training_curves import find_training_runs, plot_seed_curves

AGENTS = ("cig_rl", "cig_rl__grad_every2", "cig_rl__imitate1", "cig_rl__imitate5", "cig_rl__imitate1+prev_move",
          "cig_rl__prev_move")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="results")
    ap.add_argument("--out", default="docs/figures/cig_rl_study_training_sr")
    ap.add_argument("--agents", default=",".join(AGENTS), help="comma-separated training folder names")
    ap.add_argument("--window", type=int, default=50, help="rolling window, training episodes")
    args = ap.parse_args()
    wanted = [a for a in args.agents.split(",") if a]
    runs = [r for r in find_training_runs(f"{args.results}/train") if r.agent in wanted]
    if not runs:
        raise SystemExit(f"no training logs of {', '.join(wanted)} under {args.results}/train")
    paths = plot_seed_curves(runs, "success_rate", "training SR (%)", args.out, window=args.window, scale=100.0,
                             note=f"training branch, converged within 3 m, rolling {args.window} episodes; "
                                  "line: mean over seeds, band: min-max over seeds")
    for p in paths:
        print(p)


if __name__ == "__main__":
    main()
