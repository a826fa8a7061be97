#!/usr/bin/env bash
# Reproduces the demo model config/examples/models/demo-r18-5view.pth from scratch on the CPU
# (about 1.5 h on 2 cores: ~20 min for stage 1 and ~40 min for stage 2 on a quiet machine): the two stages of docs/training.md on the synthetic 5-camera rig,
# then float16 storage. The run directories keep the logs and curves.
#   scripts/train-demo-model.sh [RUN_DIR] [BUILD_DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runs="${1:-$here/runs/demo}"
build="${2:-$here/build}"
mvpctl="$build/service/mvpctl"
rig="$here/config/examples/synthetic-5cam.yaml"
model="$here/config/examples/models/demo-r18-5view.yaml"

# Stage 1: 2-D heatmap pretraining of the PoseResNet-18 (random scenes of 1-3 people, seed 1).
"$mvpctl" train --config "$rig" --model-config "$model" --out "$runs/backbone" \
  --stage backbone --random-scenes 3 --scene-seed 1 --seed 1 \
  --iterations 2600 --epoch-size 200 --lr 1e-3 --lr-milestones 10,12 \
  --save-every 200 --print-every 50 --threads 2
"$mvpctl" train plot "$runs/backbone"

# Stage 2: the MvP losses on the transformer, backbone frozen (other scenes: seed 2).
"$mvpctl" train --config "$rig" --model-config "$model" --init "$runs/backbone/model.pth" \
  --out "$runs/mvp" --freeze-backbone --random-scenes 3 --scene-seed 2 --seed 1 \
  --iterations 9000 --epoch-size 250 --lr 1e-3 --lr-milestones 32,35 \
  --save-every 250 --print-every 50 --threads 2
"$mvpctl" train plot "$runs/mvp"

"$mvpctl" model convert "$runs/mvp/model.pth" --model-config "$model" --fp16 \
  -o "$runs/demo-r18-5view.pth"
echo "train-demo-model: wrote $runs/demo-r18-5view.pth"
