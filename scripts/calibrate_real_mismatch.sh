#!/usr/bin/env bash
# How real_a's model-mismatch scale was chosen (docs/model_mismatch.md, section 3): Infotaxis on 400
# validation scenarios of real_a (eval branch, seed 7; never the frozen set) under the mismatch pattern
# of sim.mismatch.REAL_PATTERN scaled by each S below; the scale whose SR is nearest the paper's Table VI
# Infotaxis row (70 %) goes into ste_bench/envs/real_a.toml and real_b.toml.  The folders land in
# results/calibration/real_mismatch/real_a/infotaxis__scale_<S>; its last lines print
# each scale's SR.  Resumes (a finished folder is skipped).
#   usage: scripts/calibrate_real_mismatch.sh [S ...]     (default: 0.5 1 1.25 1.5 1.75 1.95)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
scales=("$@")
[ ${#scales[@]} -eq 0 ] && scales=(0.5 1 1.25 1.5 1.75 1.95)
for s in "${scales[@]}"; do
  mapfile -t sets < <("$BIN/python" -c "from ste_bench.sim.mismatch import scaled_pattern
for k, v in scaled_pattern($s).items(): print(f'--env-set={k}={v}')")
  NUMBA_NUM_THREADS=1 "$BIN/ste-bench" run --agent infotaxis --env real_a --seed 7 --episodes 400 \
    --workers "${WORKERS:-1}" --out results/calibration/real_mismatch --variant "scale_$s" --no-progress \
    "${sets[@]}" | grep -E "SR|model mismatch"
done
