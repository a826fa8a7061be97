#!/usr/bin/env bash
# Measures the tracker on held-out synthetic sequences (the tracking goals): the demo
# model on the demo rig's five cameras (config/examples/demo.yaml: 10 fps), 3 people, 200
# consecutive frames (--frame-stride 1) per scene seed. The seeds are ones no other script uses:
# training drew its scenes from seeds 1, 2, 3 and 8-11 (scripts/train-demo-model.sh), the demo
# shows seed 7, scripts/eval-demo-model.sh takes 1000 and 2001-2004, and demo.yaml's tracking
# section was tuned on 4001-4016 (docs/performance.md). Of the twelve held-out seeds, 3001-3006
# were read frame by frame while the tracker was developed (2026-12-24); 3007-3012 were not.
# 3013-3024 (MVPD_TRACKING_SEEDS) were first run for the appearance cue's check and are the
# unseen set for the next change. One mvpctl predict per sequence writes the tracked stream (-o) and the raw network output of the same forward passes
# (--raw-output); mvpctl eval scores both:
#   - `eval --tracking` (tracked) and `eval --tracking --raw-predictions` (raw): IDF1, MOTA, id
#     switches, false positives, misses, jitter (mm/frame^2; x 100 for mm/s^2 at 10 fps);
#   - plain `eval`: MPJPE (mm) of each stream.
# Prints one table row per sequence and stream, and the mean; JSON metrics go to OUT_DIR.
#
#   scripts/eval-tracking.sh [OUT_DIR] [BUILD_DIR]
#   MVPD_TRACKING_SEEDS="3001 ... 3012" MVPD_TRACKING_FRAMES=200 MVPD_TRACKING_THRESHOLD=0.25
#   MVPD_TRACKING_RIG=rig.yaml MVPD_TRACKING_CHECKPOINT=model.pth MVPD_TRACKING_BLANK_VIEWS=cam4
#
# MVPD_TRACKING_RIG: another rig file (e.g. demo.yaml with a `tracking:` section of other
# options) to compare tracker settings on the same sequences (`mvpctl track` replays one
# predict's raw output faster: docs/tracking.md). MVPD_TRACKING_CHECKPOINT: another model of the
# demo's config (a candidate demo model). MVPD_TRACKING_BLANK_VIEWS: those cameras lost for the
# whole sequence (predict --blank-views, as the daemon runs without them). The demo model runs at ~10 frame sets/s here
# (2 cores, quiet): about 25 s per seed, 5 minutes for the twelve.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-/tmp/mvpd-tracking-eval}"
build="${2:-$here/build}"
mvpctl="$build/mvpctl/mvpctl"
rig="${MVPD_TRACKING_RIG:-$here/config/examples/demo.yaml}"
model="$here/config/examples/models/demo-r18-5view.yaml"
ckpt="${MVPD_TRACKING_CHECKPOINT:-$here/config/examples/models/demo-r18-5view.pth}"
blank=()
if [[ -n "${MVPD_TRACKING_BLANK_VIEWS:-}" ]]; then blank=(--blank-views "$MVPD_TRACKING_BLANK_VIEWS"); fi
seeds="${MVPD_TRACKING_SEEDS:-3001 3002 3003 3004 3005 3006 3007 3008 3009 3010 3011 3012}"
frames="${MVPD_TRACKING_FRAMES:-200}"
# The demo's inference.score_threshold (what the daemon publishes from); predict's own default is
# the model config's 0.1, which keeps about twice as many duplicates.
threshold="${MVPD_TRACKING_THRESHOLD:-0.25}"
# Spinning OpenMP workers steal the time slice of the thread they wait for on a busy machine
# (docs/performance.md); passive waiting costs nothing when it is quiet.
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
mkdir -p "$out"

for seed in $seeds; do
  base="$out/seed-$seed"
  "$mvpctl" predict --config "$rig" --model-config "$model" --checkpoint "$ckpt" \
    --persons 3 --scene-seed "$seed" --frames "$frames" --frame-stride 1 --threshold "$threshold" \
    "${blank[@]}" -o "$base.tracked.json" --raw-output "$base.raw.json" >&2
  "$mvpctl" eval --tracking "$base.tracked.json" --json "$base.tracked.tracking.json" >/dev/null
  "$mvpctl" eval --tracking --raw-predictions "$base.raw.json" \
    --json "$base.raw.tracking.json" >/dev/null
  "$mvpctl" eval "$base.tracked.json" --json "$base.tracked.metrics.json" >/dev/null
  "$mvpctl" eval "$base.raw.json" --json "$base.raw.metrics.json" >/dev/null
done

# The table (python3: any interpreter with json).
python3 - "$out" "$frames" $seeds <<'EOF'
import json, sys
out, frames, seeds = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def load(seed, stream, kind):
    with open(f"{out}/seed-{seed}.{stream}.{kind}.json") as f:
        return json.load(f)["metrics"]
def fmt(v, scale=1.0, digits=1):
    return "-" if v is None else f"{v * scale:.{digits}f}"
cols = ["IDF1 %", "MOTA %", "IDSW", "FP", "miss", "persons/frame", "MPJPE mm", "jitter mm/f^2"]
print(f"{'seed':>6} {'stream':>8} " + " ".join(f"{c:>13}" for c in cols))
sums = {}
for stream in ("tracked", "raw"):
    acc = []
    for seed in seeds:
        t, m = load(seed, stream, "tracking"), load(seed, stream, "metrics")
        row = [t["idf1"], t["mota"], t["id_switches"], t["false_positives"], t["misses"],
               t["pred_persons"] / t["frames"], m["mpjpe_mm"], t["jitter_mm_per_frame2"]]
        acc.append(row)
        print(f"{seed:>6} {stream:>8} " + " ".join(
            f"{fmt(v, 100 if i < 2 else 1, 2 if i in (0, 1, 5) else (0 if i in (2, 3, 4) else 1)):>13}"
            for i, v in enumerate(row)))
    mean = [None if any(r[i] is None for r in acc) else sum(r[i] for r in acc) / len(acc)
            for i in range(len(cols))]
    print(f"{'mean':>6} {stream:>8} " + " ".join(
        f"{fmt(v, 100 if i < 2 else 1, 2 if i in (0, 1, 5) else 1):>13}"
        for i, v in enumerate(mean)))
print(f"({len(seeds)} sequences of {frames} consecutive frames; id switches per {frames} frames; "
      f"jitter x 100 = mm/s^2 at 10 fps)")
EOF
