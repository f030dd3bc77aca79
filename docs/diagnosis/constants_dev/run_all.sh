#!/usr/bin/env bash
# The dev-split runs of docs/diagnosis/constants_dev (issue 10: the planner constants
# earlier sessions set partly on the novel shapes, re-derived on the dev split; the
# candidate gap, set on the dev split before, and the stage-2 score's translation scale
# re-checked beside them). Two runs at a time, one process each; a run whose cells are
# all there is skipped (resumable).
#   bash docs/diagnosis/constants_dev/run_all.sh
set -euo pipefail
cd "$(dirname "$0")/../../.."
source env.bash
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
here=docs/diagnosis/constants_dev
F=full-proposed-n50 R=rotate-proposed-n50 T=translate-proposed-n50
runs=(
  "base $F $R $T"
  "stop_orientation_0.75deg $F $R $T"
  "stop_orientation_3deg $F $R $T"
  "stop_position_2.5mm $F $T"
  "stop_position_10mm $F $T"
  "start_clearance_2mm $F $T"
  "start_clearance_4mm $F $T"
  "stage1_edge_margin_1cm $F"
  "stage1_edge_margin_4cm $F"
  "candidate_gap_3.5mm $F $T"
  "candidate_gap_5mm $F $T"
  "score_scale_2.5cm $F $R $T"
  "score_scale_10cm $F $R $T"
)
one() {
  local name=$1; shift
  local missing=()
  for cell in "$@"; do [ -f "$here/$name/cells/$cell.json" ] || missing+=("$cell"); done
  [ ${#missing[@]} -eq 0 ] && { echo "$name: done"; return; }
  local config=()
  [ -f "$here/$name/graph.yaml" ] && config=(--config "$here/$name/graph.yaml")
  python -m push_learning.evaluation.reproduce --split dev --trials 100 --cells "${missing[@]}" --no-fig10 \
    --processes 1 "${config[@]}" --out "$here/$name" > "/tmp/constants_dev_$name.log" 2>&1
  echo "$name: ${missing[*]} finished"
}
for run in "${runs[@]}"; do
  one $run &
  while [ "$(jobs -rp | wc -l)" -ge 2 ]; do wait -n; done
done
wait
echo ALL FINISHED
