#!/usr/bin/env bash
# Acceptance: scripts/multihost-demo.sh --frames 20 --out DIR succeeds, DIR holds 20
# pose frames of the inference node with the synthetic people (about three tracked persons per
# frame, 15 joints each inside the capture volume: multihost_check.py poses) and a status in
# which all five cameras stream, cam0-cam2 from one capture node and cam3-cam4 from the other.
# Catches: the split rig not producing poses (frames not crossing the links, sets never
# complete across hosts), poses that are not the scene's (views mixed up across nodes), a status
# that hides remote cameras or names the wrong node, and namespaces left after the demo.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
MH_ID="${MH_ID}d" MH_BUILD_DIR="$MH_BUILD_DIR" "$source_dir/scripts/multihost-demo.sh" \
  --frames 20 --out "$tmp/out" >"$tmp/demo.out" 2>&1 || {
  cat "$tmp/demo.out" >&2
  fail "multihost-demo.sh failed"
}
cat "$tmp/demo.out"
grep -q "^${MH_ID}d-" <<<"$(ip netns list)" && fail "the demo left namespaces: $(ip netns list)"
[[ "$(grep -c . "$tmp/out/poses.jsonl")" == 20 ]] || fail "poses.jsonl has $(grep -c . "$tmp/out/poses.jsonl") lines, expected 20"
# 3 +- 1.5 persons per frame (multihost_check.py's default: the demo model over ~2 s of the
# wall-clock scene); equal_test.sh checks the split rig against a single host exactly.
"${MH_CHECK[@]}" poses "$tmp/out/poses.jsonl" --rig multihost --frames 20 || fail "poses"
"${MH_CHECK[@]}" status --rig multihost --cameras cam0,cam1,cam2,cam3,cam4 <"$tmp/out/status.json" >/dev/null ||
  fail "status.json"
# cam0-2 share one capture node, cam3-4 the other; on one machine the clock offsets are ~0.
"$MH_PYTHON" - "$tmp/out/status.json" <<'PY' || fail "status.json's camera sources"
import json, sys
s = json.load(open(sys.argv[1]))
src = {c["name"]: c.get("source", {}).get("pid") for c in s["cameras"]}
a, b = {src[f"cam{i}"] for i in range(3)}, {src[f"cam{i}"] for i in (3, 4)}
assert len(a) == 1 and len(b) == 1 and a != b and None not in a | b, f"sources {src}"
for c in s["cameras"]:
    off = c.get("clock_offset_ms")
    assert off is not None and abs(off) < 50, f"{c['name']}: clock offset {off} ms on one machine"
PY
echo "PASS: multihost demo, 20 frames"
