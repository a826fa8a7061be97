#!/usr/bin/env bash
# Writes the demo checkpoint config/examples/models/demo-r18-5view.pth (seeded, untrained, in the
# official torch.save format) with the freshly built mvpctl, unless it is already there and newer
# than its model config. Called by setup.sh and test.sh; needs no network and no Python.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build}"
model_dir="$here/config/examples/models"
out="$model_dir/demo-r18-5view.pth"
if [[ -f "$out" && "$out" -nt "$model_dir/demo-r18-5view.yaml" ]]; then
  exit 0
fi
"$build/service/mvpctl" model init --model-config "$model_dir/demo-r18-5view.yaml" --seed 1 -o "$out"
