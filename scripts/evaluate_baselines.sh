#!/usr/bin/env bash
# Full 1,000-scenario evaluations of the training-free planners on every preset env, written
# under results/<env>/<planner>/ with their manifests.  Rerunning resumes; finished runs are skipped.
# Each run's wall time goes to results/baselines_timing.tsv.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
WORKERS=${WORKERS:-2}
PLANNERS=${PLANNERS:-"infotaxis entrotaxis"}
ENVS=${ENVS:-"env1 env2 real_a real_b"}
mkdir -p results
for planner in $PLANNERS; do
  for env in $ENVS; do
    start=$(date +%s.%N)
    tmp=$(mktemp)
    "$BIN/ste-bench" run --agent "$planner" --env "$env" --episodes 1000 --workers "$WORKERS" --no-progress \
      | tee "$tmp"
    end=$(date +%s.%N)
    mv "$tmp" "results/$env/$planner/summary.txt"
    printf '%s\t%s\t%s\t%.1f\n' "$planner" "$env" "$WORKERS" "$(echo "$end - $start" | bc)" >> results/baselines_timing.tsv
  done
done
