#!/usr/bin/env bash
# The 1,000-scenario evaluations behind the explanatory rows of `make tables`, beyond the
# main rows of scripts/evaluate_baselines.sh and scripts/train_evaluate_cig_rl.sh:
#
#   floors       random_heading, head_to_estimate            -> results/<env>/<planner>/
#   action set   infotaxis / entrotaxis with 8 and 16 headings -> results/<env>/<planner>__h8, __h16
#   legacy grid  infotaxis / entrotaxis, the public code's reading grid -> results/<env>/<planner>__legacy_grid
#   beyond       space_aware_infotaxis / dcee with 4 and 16 headings, and with 4 on real_a / real_b
#                -> results/<env>/<planner>[__h16]/ (their robustness cells: paper_tables/specs/robustness.toml)
#   source rules the checkpoints of mvg_rddpg park_env and agdc shi_env (trained under their public code's own
#                rules; scored under the clip rule they trained with) -> results/<env>/<agent>__<variant>-<profile>[-seedN]
#   stop rule    the main planners, the floors, the legacy grid, 8/16 headings and the CIG-RL checkpoints under
#                the looser stop rule position std < 1 m     -> results/stop_1m/<env>/<planner>[__<label>]/
#
# Each block is a list of `ste-bench run` commands; rerunning resumes, and finished runs write nothing.
# Usage: scripts/evaluate_table_rows.sh [floors|headings|legacy|beyond|source|stop|all]   (default all)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
WORKERS=${WORKERS:-2}
ENVS=${ENVS:-"env1 env2"}
WHAT=${1:-all}
run() { "$BIN/ste-bench" run --episodes 1000 --workers "$WORKERS" --no-progress "$@"; }

if [[ $WHAT == floors || $WHAT == all ]]; then
  for env in $ENVS; do
    for planner in random_heading head_to_estimate; do run --agent "$planner" --env "$env"; done
  done
fi
if [[ $WHAT == headings || $WHAT == all ]]; then
  for env in $ENVS; do
    for planner in infotaxis entrotaxis; do
      for n in 8 16; do run --agent "$planner" --env "$env" --config "n_headings=$n" --variant "h$n"; done
    done
  done
fi
if [[ $WHAT == legacy || $WHAT == all ]]; then
  for env in $ENVS; do
    for planner in infotaxis entrotaxis; do
      run --agent "$planner" --env "$env" --config reading_grid=legacy --variant legacy_grid
    done
  done
fi
if [[ $WHAT == beyond || $WHAT == all ]]; then
  for planner in space_aware_infotaxis dcee; do
    for env in $ENVS; do
      run --agent "$planner" --env "$env"
      run --agent "$planner" --env "$env" --config n_headings=16 --variant h16
    done
    for env in real_a real_b; do run --agent "$planner" --env "$env"; done
  done
fi
if [[ $WHAT == source || $WHAT == all ]]; then
  for env in $ENVS; do
    for ckpt in results/train/"$env"/mvg_rddpg__park_env/*/ results/train/"$env"/agdc__shi_env/*/; do
      folder=$(basename "$(dirname "$ckpt")")
      [[ -f $ckpt/model.zip ]] && run --agent "${folder%%__*}" --env "$env" --checkpoint "$ckpt"
    done
  done
fi
if [[ $WHAT == stop || $WHAT == all ]]; then
  loose=(--env-set convergence_threshold=1.0 --out results/stop_1m)
  for env in $ENVS; do
    for planner in infotaxis entrotaxis random_heading head_to_estimate; do
      run --agent "$planner" --env "$env" "${loose[@]}"
    done
    for planner in infotaxis entrotaxis; do
      run --agent "$planner" --env "$env" --config reading_grid=legacy --variant legacy_grid "${loose[@]}"
      for n in 8 16; do run --agent "$planner" --env "$env" --config "n_headings=$n" --variant "h$n" "${loose[@]}"; done
    done
    for ckpt in results/train/"$env"/cig_rl*/*/; do
      [[ -f $ckpt/model.zip ]] && run --agent cig_rl --env "$env" --checkpoint "$ckpt" "${loose[@]}"
    done
  done
fi
