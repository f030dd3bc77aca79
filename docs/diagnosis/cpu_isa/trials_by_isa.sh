#!/bin/bash
# Trials 0-5 of object1 in the test split's full-proposed-n50 cell, run here (a) at each
# commit given (a worktree of it, its Python packages ahead of the install's) and (b) at
# the checkout with torch's CPU kernels pinned to narrower instruction sets, against the
# stored cell (docs/results/cells/full-proposed-n50.json, run at e3eddf2 in an earlier
# session). Prints stage-1 + stage-2 pushes a trial. Usage, from the checkout with
# env.bash sourced:  bash docs/diagnosis/cpu_isa/trials_by_isa.sh [COMMIT ...]
set -euo pipefail
repo=$(git rev-parse --show-toplevel)
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"; git -C "$repo" worktree prune' EXIT
run() {   # run LABEL DIR [VAR=VALUE ...]: the six trials from DIR's code
  local label=$1 dir=$2; shift 2
  local path=""
  for package in push_common push_learning push_perception push_planner push_sim push_bringup; do
    path="$path:$dir/ros2_ws/src/$package"
  done
  rm -rf "$scratch/out"
  (cd "$dir" && env "$@" PYTHONPATH="${path#:}:${PYTHONPATH:-}" python -m push_learning.evaluation.reproduce \
     --split test --trials 6 --shapes object1 --cells full-proposed-n50 --no-fig10 --processes 1 \
     --out "$scratch/out" >/dev/null 2>&1)
  python - "$label" "$scratch/out/cells/full-proposed-n50.json" <<'PY'
import json, sys
trials = json.load(open(sys.argv[2]))['trials']
print(f"{sys.argv[1]:<60} " + '  '.join(f"{t['stage1_steps']}+{t['stage2_steps']}" for t in trials))
PY
}
python - "$repo/docs/results/cells/full-proposed-n50.json" <<'PY'
import json, sys
trials = [t for t in json.load(open(sys.argv[1]))['trials'] if t['shape'] == 'object1'][:6]
print(f"{'stored (e3eddf2, an earlier session)':<60} " + '  '.join(f"{t['stage1_steps']}+{t['stage2_steps']}" for t in trials))
PY
for commit in "$@"; do
  git -C "$repo" worktree add --detach "$scratch/wt_$commit" "$commit" >/dev/null 2>&1
  run "commit $commit" "$scratch/wt_$commit"
done
run "checkout $(git -C "$repo" rev-parse --short HEAD), as this machine dispatches" "$repo"
run "  ATEN_CPU_CAPABILITY=avx2" "$repo" ATEN_CPU_CAPABILITY=avx2
run "  MKL_ENABLE_INSTRUCTIONS=AVX2" "$repo" MKL_ENABLE_INSTRUCTIONS=AVX2
run "  ONEDNN_MAX_CPU_ISA=AVX512_CORE" "$repo" ONEDNN_MAX_CPU_ISA=AVX512_CORE
run "  ONEDNN_MAX_CPU_ISA=AVX2" "$repo" ONEDNN_MAX_CPU_ISA=AVX2
run "  ONEDNN_MAX_CPU_ISA=AVX2 MKL_CBWR=AVX2" "$repo" ONEDNN_MAX_CPU_ISA=AVX2 MKL_CBWR=AVX2
run "  ONEDNN_MAX_CPU_ISA=SSE41" "$repo" ONEDNN_MAX_CPU_ISA=SSE41
