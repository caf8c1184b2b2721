#!/usr/bin/env bash
# Train CIG-RL under a profile on env1 and env2 (two single-threaded processes: both cores), then
# evaluate each checkpoint on the 1,000 frozen scenarios (2 workers) into results/<env>/cig_rl__<label>/
# with a summary.txt.  Rerunning resumes an interrupted training or evaluation; finished ones are skipped.
#   PROFILE=short VARIANT=default scripts/train_evaluate_cig_rl.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
PROFILE=${PROFILE:-short}
VARIANT=${VARIANT:-default}
SEED=${SEED:-0}
ENVS=${ENVS:-"env1 env2"}
label=cig_rl; [ "$VARIANT" = default ] || label="cig_rl__$VARIANT"
results_label=$PROFILE; [ "$VARIANT" = default ] || results_label="$VARIANT-$PROFILE"
[ "$SEED" = 0 ] || results_label="$results_label-seed$SEED"
mkdir -p results/train/logs
for env in $ENVS; do
  OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 "$BIN/ste-bench" train --agent cig_rl --env "$env" --profile "$PROFILE" \
    --variant "$VARIANT" --seed "$SEED" --no-progress > "results/train/logs/${label}_${env}_${PROFILE}_seed${SEED}.log" 2>&1 &
done
wait
for env in $ENVS; do
  mkdir -p "results/$env/cig_rl__$results_label"
  "$BIN/ste-bench" run --agent cig_rl --env "$env" --workers 2 --no-progress \
    --checkpoint "results/train/$env/$label/$PROFILE-seed$SEED" | tee "results/$env/cig_rl__$results_label/summary.txt.tmp"
  mv "results/$env/cig_rl__$results_label/summary.txt.tmp" "results/$env/cig_rl__$results_label/summary.txt"
done
