"""Print the convention-calibration table (markdown) from results/calibration, beside the paper's rows.

Usage: python scripts/calibration_table.py results/calibration

For each (planner, env, convergence metric) run it prints our SR (95% Wilson CI) and MTD under two
success rules, computed from the same episodes: "converged and error <= 1 m" (the suite's default)
and "error <= 1 m at the end, converged or not", and the paper's Table III numbers, labelled as such.
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

from ste_bench.report.metrics import mean_travel_distance, success_rate
from ste_bench.runner.records import find_results, load_results, read_manifest


def main(root: str) -> None:
    paper = tomllib.loads(Path("paper_tables/paper_numbers.toml").read_text())["table3"]
    print("| planner | env | convergence metric (< 0.1) | n | SR, converged & err<=1 m | MTD (m) "
          "| SR, err<=1 m at end | median steps | paper SR | paper MTD |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for csv_path in find_results(Path(root)):
        manifest = read_manifest(csv_path.parent)
        spec = manifest["config"]["env"]["spec"]
        df = load_results(csv_path)
        rows.append((df["planner"].iloc[0], spec["name"], spec["convergence_metric"], df, spec["success_radius"]))
    for planner, env, metric, df, radius in sorted(rows, key=lambda r: r[:3]):
        sr = success_rate(df["success"].to_numpy())
        m = mean_travel_distance(df["distance_m"].to_numpy(), df["success"].to_numpy())
        loose = success_rate((df["error_m"] <= radius).to_numpy())
        p = paper.get(env, {}).get(planner, {})
        print(f"| {planner} | {env} | {metric} | {len(df)} | {sr.format(scale=100, digits=1, unit='%')} "
              f"| {m.format(digits=1)} | {loose.format(scale=100, digits=1, unit='%')} "
              f"| {int(df['steps'].median())} | {p.get('sr', '-')} | {p.get('mtd', '-')} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/calibration")
