#!/usr/bin/env bash
# Pins down the paper's open conventions by evidence (docs/conventions.md).
# Runs Infotaxis and Entrotaxis on env1 and env2 under both convergence metrics (threshold 0.1) on the
# first N frozen eval scenarios, then prints the comparison with the paper's Table III rows.
set -euo pipefail
cd "$(dirname "$0")/.."
N=${N:-200}
WORKERS=${WORKERS:-2}
BIN=${BIN:-.venv/bin}
for planner in infotaxis entrotaxis; do
  for env in env1 env2; do
    for metric in position_std_m normalised_std; do
      "$BIN/ste-bench" run --agent "$planner" --env "$env" --episodes "$N" --workers "$WORKERS" \
        --variant "conv_$metric" --env-set "convergence_metric=$metric" --out results/calibration --no-progress
    done
  done
done
"$BIN/python" scripts/calibration_table.py results/calibration
