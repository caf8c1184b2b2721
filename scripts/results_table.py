"""Print a markdown table of the committed 1,000-scenario results (training-free planners, the
learned planners trained with the `short` profile and the CIG-RL study's chosen variant), beside the
paper's Table III / VI numbers (labelled as the paper's).  A results folder ``<planner>__<label>`` is
listed under its planner name with the label.

Usage: python scripts/results_table.py [results]
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

from ste_bench.report.metrics import decision_time, mean_travel_distance, paired_comparison, success_rate
from ste_bench.runner.records import load_results

PLANNERS = ("infotaxis", "entrotaxis", "random_heading", "head_to_estimate",
            "cig_rl__short", "cig_rl__short-seed1", "cig_rl__short-seed2",
            "cig_rl__short-stoch-feasible", "cig_rl__short-seed1-stoch-feasible", "cig_rl__short-seed2-stoch-feasible",
            "cig_rl__wo_curiosity-short",
            "pc_dqn__short", "pc_dqn__short-seed1", "agdc__short", "agdc__short-seed1",
            "aid_rl__short", "aid_rl__short-seed1", "aid_rl__short-seed2", "gmm_ig_rl__short", "gmm_ig_rl__short-seed1",
            "mvg_rddpg__short", "mvg_rddpg__short-trained_env1",
            # The CIG-RL study's chosen labelled variant (docs/cig_rl_study.md), both evaluation modes.
            *(f"cig_rl__imitate1+prev_move-{profile}{seed}-{mode}" for profile in ("short", "screen")
              for mode in ("stoch-feasible", "det") for seed in ("", "-seed1", "-seed2")))
ENVS = ("env1", "env2", "real_a", "real_b")


def main(root: str) -> None:
    paper = tomllib.loads(Path("paper_tables/paper_numbers.toml").read_text())
    print("| planner | env | n | SR (ours, 95% CI) | MTD m (ours, 95% CI) | mean steps | decision ms | paper SR "
          "| paper MTD / SN |")
    print("|---|---|---|---|---|---|---|---|---|")
    for planner in PLANNERS:
        for env in ENVS:
            d = Path(root) / env / planner
            if not (d / "episodes.csv").is_file():
                continue
            df = load_results(d)
            sr = success_rate(df["success"].to_numpy())
            m = mean_travel_distance(df["distance_m"].to_numpy(), df["success"].to_numpy())
            t = decision_time(df["decision_time_mean_s"].to_numpy(), df["n_decisions"].to_numpy())["mean"]
            key = planner.split("__")[0]
            if env.startswith("env"):
                p = paper["table3"].get(env, {}).get(key, {})
                p_sr, p_2 = p.get("sr", "-"), p.get("mtd", "-")
            else:
                p = paper["table6"].get(key, {}).get(env, {})
                p_sr, p_2 = p.get("sr", "-"), (f"SN {p['sn']} (real gym, 10 trials)" if p else "-")
            print(f"| {planner} | {env} | {len(df)} | {sr.format(scale=100, digits=1, unit='%')} "
                  f"| {m.format(digits=1)} | {df['steps'].mean():.1f} | {t.value * 1e3:.2f} | {p_sr} | {p_2} |")


def paired(root: str, a: str = "infotaxis", b: str = "entrotaxis") -> None:
    """Paired comparison of two planners on the same frozen scenarios, per env."""
    print(f"\n| env | n shared | SR {a} - {b} (95% paired bootstrap CI) | {a} only / {b} only | McNemar p "
          f"| MTD {a} - {b} on scenarios both solved, m |")
    print("|---|---|---|---|---|---|")
    for env in ENVS:
        da, db = Path(root) / env / a, Path(root) / env / b
        if not ((da / "episodes.csv").is_file() and (db / "episodes.csv").is_file()):
            continue
        ra, rb = load_results(da), load_results(db)
        c = paired_comparison(ra["scenario_id"], ra["success"], ra["distance_m"],
                              rb["scenario_id"], rb["success"], rb["distance_m"])
        print(f"| {env} | {c.n_shared} | {c.sr_diff.format(scale=100, digits=1, unit='pp')} "
              f"| {c.a_only} / {c.b_only} | {c.mcnemar_p:.2g} | {c.mtd_diff.format(digits=1)} |")


if __name__ == "__main__":
    root = sys.argv[1] if len(sys.argv) > 1 else "results"
    main(root)
    paired(root)
    paired(root, "cig_rl__short", "infotaxis")
    paired(root, "cig_rl__short", "cig_rl__short-seed1")
    paired(root, "cig_rl__short", "cig_rl__wo_curiosity-short")
    paired(root, "pc_dqn__short", "cig_rl__short")
    paired(root, "agdc__short", "cig_rl__short")
    paired(root, "aid_rl__short", "cig_rl__short")
    paired(root, "gmm_ig_rl__short", "cig_rl__short")
    paired(root, "mvg_rddpg__short", "cig_rl__short")
    paired(root, "aid_rl__short", "infotaxis")
    study = "cig_rl__imitate1+prev_move-short-stoch-feasible"
    paired(root, study, "infotaxis")
    paired(root, study, "head_to_estimate")
    paired(root, study, "cig_rl__short")
