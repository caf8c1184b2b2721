#!/usr/bin/env bash
# Validation curves and the "best on validation" second reading of training folders:
#   1. `ste-bench curve DIR` scores each snapshot and the final model on 100 validation scenarios (eval branch,
#      seed 7) into DIR/curve.csv (resumable);
#   2. when the best point on validation is a snapshot (not the final model), that snapshot is scored on the
#      1,000 frozen scenarios of the env: results/<env>/<agent>__<label>-step<S>/, beside the final model's row.
# Usage: scripts/score_curves.sh results/train/env1/pc_dqn__info_obs/short-seed0 [more folders...]
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
WORKERS=${WORKERS:-1}
for dir in "$@"; do
  "$BIN/ste-bench" curve "$dir" --workers "$WORKERS" --no-progress
  best=$("$BIN/python" - "$dir" <<'PY'
import sys
import pandas as pd
curve = pd.read_csv(f"{sys.argv[1]}/curve.csv")
row = curve[curve["best"]].iloc[0]
print("" if bool(row["final"]) else row["model"])
PY
)
  if [[ -n $best ]]; then
    agent=$(basename "$(dirname "$dir")"); agent=${agent%%__*}
    env=$(basename "$(dirname "$(dirname "$dir")")")
    "$BIN/ste-bench" run --agent "$agent" --env "$env" --checkpoint "$dir/$best" --episodes 1000 \
      --workers "$WORKERS" --no-progress
  fi
done
