#!/usr/bin/env bash
# The reward audit of every learned planner under its default config (docs/learned_planners.md):
# `ste-bench audit` on env1 and env2, 60 validation scenarios (eval branch, seed 7), the `short`
# training env; Markdown and JSON into results/audit/, then the summary table of the doc.
# Then the readings of CIG-RL's, PC-DQN's, AID-RL's and GMM IG-RL's rewards that the doc compares
# (--set, --variant).  About 40 core-minutes; two at a time (AUDIT_JOBS); SKIP_DONE=1 keeps the audits
# already written.  When the training protocol made the aligned readings the defaults, the audits already run under
# them were renamed to the names below (their label too, nothing recomputed: the audit's numbers do not
# depend on the label); rerunning without SKIP_DONE writes the same numbers.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
OUT=results/audit
mkdir -p "$OUT"
export NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1
one() {  # name, then the audit's arguments
  local name=$1; shift
  "$PY" -m ste_bench.cli audit --episodes 60 --seed 7 --no-progress --markdown "$OUT/$name.md" --json "$OUT/$name.json" "$@" > /dev/null
  echo "audit: $name done" >&2
}
jobs_list=()
for env in env1 env2; do
  for agent in cig_rl pc_dqn agdc aid_rl gmm_ig_rl mvg_rddpg; do
    jobs_list+=("${agent}_${env} --agent $agent --env $env")
  done
  jobs_list+=("cig_rl_metres_${env} --agent cig_rl --env $env --set reward.distance_units=metres")
  jobs_list+=("cig_rl_cells200_${env} --agent cig_rl --env $env --set reward.mi_cells=200")
  jobs_list+=("cig_rl_mi_x30_${env} --agent cig_rl --env $env --set reward.information_weight=30")
  # what PC-DQN's and AID-RL's sources leave open (their rewards are not public; they get CIG-RL's):
  # the weight of I, 30 by default under the training protocol; 1 (Eq. 19 as written, the former default)
  # and 10 ranked otherwise
  for agent in pc_dqn aid_rl; do
    jobs_list+=("${agent}_mi_x1_${env} --agent $agent --env $env --variant mi_x1")
    jobs_list+=("${agent}_mi_x10_${env} --agent $agent --env $env --variant mi_x10")
  done
  # what GMM IG-RL's sources leave open: the weight of the GMM information gain against the distance
  # term (10 by default under the training protocol; 1, the former default, is ig_x1), and the parameters the
  # mixture is fitted over
  jobs_list+=("gmm_ig_rl_ig_x1_${env} --agent gmm_ig_rl --env $env --variant ig_x1")
  jobs_list+=("gmm_ig_rl_ig_x1_xy_${env} --agent gmm_ig_rl --env $env --variant ig_x1 --set gmm_dims=xy")
  # the variants trained under their public code's own episode rules (clip at the edge, their goal tests)
  jobs_list+=("mvg_rddpg_park_env_${env} --agent mvg_rddpg --env $env --variant park_env")
  jobs_list+=("agdc_shi_env_${env} --agent agdc --env $env --variant shi_env")
done
running=0
for job in "${jobs_list[@]}"; do
  name=${job%% *}
  if [[ -n "${SKIP_DONE:-}" && -f "$OUT/$name.json" ]]; then continue; fi  # resume: keep finished audits
  # shellcheck disable=SC2086
  one $job &
  running=$((running + 1))
  if (( running >= ${AUDIT_JOBS:-2} )); then wait -n; running=$((running - 1)); fi
done
wait
"$PY" scripts/audit_summary.py "$OUT"
