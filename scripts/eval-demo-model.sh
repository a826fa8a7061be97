#!/usr/bin/env bash
# Measures the demo model on held-out synthetic data (scene seeds the training never drew: it
# drew its scenes from seeds 1, 2, 3, 8, 9 and 10 by splitmix64, these are single scenes and
# other random draws), with mvpctl predict + mvpctl eval. Prints the paper's table for each set and writes
# the JSON metrics into OUT_DIR. The model's own output (--no-tracking): the tracker would merge
# its duplicates on the single-scene sequences and hide what this measures.
#   scripts/eval-demo-model.sh [OUT_DIR] [BUILD_DIR] [CHECKPOINT]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-/tmp/mvpd-demo-eval}"
build="${2:-$here/build}"
ckpt="${3:-$here/config/examples/models/demo-r18-5view.pth}"
mvpctl="$build/mvpctl/mvpctl"
rig="${MVPD_EVAL_RIG:-$here/config/examples/synthetic-5cam.yaml}"  # MVPD_EVAL_RIG: e.g. the actors rig
model="$here/config/examples/models/demo-r18-5view.yaml"
frames="${MVPD_EVAL_FRAMES:-100}"
# The steps after the network (mvpctl predict --post): all = the demo's (config/examples/demo.yaml
# switches on the heatmap refinement and the duplicate suppression with their default
# settings); none = the network's own poses.
post="${MVPD_EVAL_POST:-all}"
mkdir -p "$out"

run() {  # name, predict flags...
  local name="$1"
  shift
  "$mvpctl" predict --config "$rig" --model-config "$model" --checkpoint "$ckpt" \
    --frames "$frames" --no-tracking --post "$post" "$@" -o "$out/$name.frames.json"
  echo "== $name ($*)"
  "$mvpctl" eval "$out/$name.frames.json" --json "$out/$name.metrics.json"
}

run mixed-1to3 --random-scenes 3 --scene-seed 1000
# The same rows at the demo's score threshold (config/examples/demo.yaml): what the daemon hands
# the tracker; the breakdown's "kept rows per GT person" counts its duplicates.
demo_threshold="$(sed -n 's/^ *score_threshold: *\([0-9.]*\).*/\1/p' "$here/config/examples/demo.yaml")"
echo "== mixed-1to3 at the demo's score threshold $demo_threshold"
"$mvpctl" eval "$out/mixed-1to3.frames.json" --threshold "$demo_threshold" --threshold-all-rows \
  --json "$out/mixed-1to3-demo-threshold.metrics.json"
for p in 1 2 3 4; do
  run "persons-$p" --persons "$p" --scene-seed $((2000 + p)) --frame-stride 7
done
# Fewer useful views: the model's input stays 5 views (cat_proj fusion fixes the count), the
# lost cameras are absent views (masked out of the network, as the daemon does). Same scenes as mixed-1to3.
run views-4 --random-scenes 3 --scene-seed 1000 --blank-views cam4
run views-3 --random-scenes 3 --scene-seed 1000 --blank-views cam2,cam4
