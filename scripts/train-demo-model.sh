#!/usr/bin/env bash
# Reproduces the demo model config/examples/models/demo-r18-5view.pth from scratch on the CPU
# (about 4.9 h on 2 cores on a quiet machine: ~20 min for stage 1, ~45 min for stage 2, ~65 min
# for stage 3, ~42 min for stage 4, ~26 min for stage 5, ~39 min for stage 6, ~34 min for stage
# 7): the seven stages of docs/training.md on the synthetic 5-camera rig, then float16 storage. The run directories keep
# the logs and curves.
#   scripts/train-demo-model.sh [RUN_DIR] [BUILD_DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runs="${1:-$here/runs/demo}"
build="${2:-$here/build}"
mvpctl="$build/mvpctl/mvpctl"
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
# Stage 2's float16 checkpoint was the demo model until 2026-12-22; stage 3 starts from it (the
# float16 file, as the committed run did, so that the script gives the same weights).
"$mvpctl" model convert "$runs/mvp/model.pth" --model-config "$model" --fp16 \
  -o "$runs/stage2-fp16.pth"

# Stage 3: a warm restart of stage 2 (the LR back at 1e-3, fresh Adam state) on new scenes
# (seed 3), 16000 iterations, x0.1 at epochs 58 and 62: stage 2's curve was still falling at
# 1e-3 when its LR dropped (docs/training.md, "The demo model").
"$mvpctl" train --config "$rig" --model-config "$model" --init "$runs/stage2-fp16.pth" \
  --out "$runs/stage3" --freeze-backbone --random-scenes 3 --scene-seed 3 --seed 1 \
  --iterations 16000 --epoch-size 250 --lr 1e-3 --lr-milestones 58,62 \
  --save-every 250 --print-every 50 --threads 2
"$mvpctl" train plot "$runs/stage3"

# Stage 3's float16 checkpoint was the demo model until 2026-12-23; stage 4 starts from it.
"$mvpctl" model convert "$runs/stage3/model.pth" --model-config "$model" --fp16 \
  -o "$runs/stage3-fp16.pth"

# Stage 4: stage 1 again, 8000 more iterations of the 2-D heatmaps (scene seed 8), the
# transformer untouched: stage 1's 2600 iterations left the head's peaks ~27 px from the joints,
# and the decoder could not do better than its features (docs/training.md, "What limits the
# decoder").
"$mvpctl" train --config "$rig" --model-config "$model" --init "$runs/stage3-fp16.pth" \
  --out "$runs/stage4-backbone" --stage backbone --random-scenes 3 --scene-seed 8 --seed 1 \
  --iterations 8000 --epoch-size 500 --lr 1e-3 --lr-milestones 14,15 \
  --save-every 500 --print-every 50 --threads 2
"$mvpctl" train plot "$runs/stage4-backbone"

# Stage 5: the transformer on the new features, backbone frozen (scene seed 9), x0.1 at epochs
# 20 and 22.
"$mvpctl" train --config "$rig" --model-config "$model" --init "$runs/stage4-backbone/model.pth" \
  --out "$runs/stage5" --freeze-backbone --random-scenes 3 --scene-seed 9 --seed 1 \
  --iterations 6000 --epoch-size 250 --lr 1e-3 --lr-milestones 20,22 \
  --save-every 250 --print-every 50 --threads 2
"$mvpctl" train plot "$runs/stage5"

# Stage 6: the same decoder at 1e-4 for 8000 iterations, then 1e-5 (scene seed 10): stage 5's
# curve fell fastest in its 500 iterations at 1e-4.
"$mvpctl" train --config "$rig" --model-config "$model" --init "$runs/stage5/model.pth" \
  --out "$runs/stage6" --freeze-backbone --random-scenes 3 --scene-seed 10 --seed 1 \
  --iterations 9000 --epoch-size 250 --lr 1e-4 --lr-milestones 32 \
  --save-every 250 --print-every 50 --threads 2
"$mvpctl" train plot "$runs/stage6"

# Stage 7: 8000 more iterations of the same, from stage 6's float32 weights (1e-4, then 1e-5
# at epoch 28; scene seed 11). Its curve had flattened to ~7 mm per 8000 iterations.
"$mvpctl" train --config "$rig" --model-config "$model" --init "$runs/stage6/model.pth" \
  --out "$runs/stage7" --freeze-backbone --random-scenes 3 --scene-seed 11 --seed 1 \
  --iterations 8000 --epoch-size 250 --lr 1e-4 --lr-milestones 28 \
  --save-every 250 --print-every 50 --threads 2
"$mvpctl" train plot "$runs/stage7"

"$mvpctl" model convert "$runs/stage7/model.pth" --model-config "$model" --fp16 \
  -o "$runs/demo-r18-5view.pth"
echo "train-demo-model: wrote $runs/demo-r18-5view.pth"
