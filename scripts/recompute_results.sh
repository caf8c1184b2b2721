#!/usr/bin/env bash
# Recompute every committed result of the training-free planners from the current commit: the full
# 1,000-scenario evaluations (scripts/evaluate_baselines.sh) and the convention calibration
# (scripts/calibrate_conventions.sh).  Old rows are removed first (git keeps them): a rerun with an
# identical config would otherwise resume, i.e. keep the old rows.  Needs a clean work tree so that
# every manifest names the commit that produced it.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ -n "$(git status --porcelain -- ste_bench)" ]]; then
  echo "recompute_results: ste_bench/ has uncommitted changes; commit first so manifests name the code" >&2
  exit 2
fi
for env in env1 env2 real_a real_b; do
  rm -rf "results/$env/infotaxis" "results/$env/entrotaxis"
done
rm -rf results/calibration results/baselines_timing.tsv
mkdir -p results/calibration
printf 'planner\tenv\tworkers\twall_s\n' > results/baselines_timing.tsv
scripts/evaluate_baselines.sh
scripts/calibrate_conventions.sh > results/calibration/calibration_log.txt 2>&1
tail -12 results/calibration/calibration_log.txt
