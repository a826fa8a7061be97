#!/usr/bin/env bash
# The split rig's poses equal the single-host demo's for the same frames, across
# namespaces: capture-a and capture-b (frames as ENCODING, raw or jpeg) feed the inference node
# on host 3, and on the same host a single-process daemon runs the demo rig (service.role all,
# rig `reference`) with the same cameras and model at the same time. Both publish raw
# detections (tracking off, so a frame's poses depend on that frame set alone); the synthetic
# scenes of all processes count frames on one real-time grid, so a frame set of the same instant
# has the same stamp_ns in both streams. The cameras run at 1 fps so that both daemons infer every
# set. raw: every common frame's persons the same, each within 0.01 mm (mean over joints: two
# processes' CPU arithmetic may differ in the last digits, service.FramesTest says more). jpeg
# (quality 90): half of the persons within 30 mm (mean over joints) of one of the reference's and
# 90 % within 120 mm. Measured with the stage-5 demo model (2026-12-23): 72 persons of 12 frames,
# each the reference's person of the same score (within 0.02), median 20 mm, 54 within 30 mm, 69
# within 60, all within 115; its own error is ~146 mm. (The stage-3 model, whose backbone had
# learned less fine detail, moved all 52 persons of 11 frames by at most 10.7 mm.)
# Catches: frames altered on the way (pixel format, stride, colour order, truncated samples),
# views assigned to the wrong model input, sets assembled from different instants across hosts.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
encoding="${1:?usage: equal_test.sh raw|jpeg}"
mh_rig_variants "$examples/multihost" "$tmp/split" --encoding "$encoding" --fps 1 --no-tracking
mh_reference_rig "$tmp/reference.yaml" reference --fps 1 --no-tracking --http-port 9466
if [[ "$encoding" == jpeg ]]; then
  # The network's own poses on both sides: the heatmap refinement snaps a joint onto a peak that
  # the JPEG's noise may move by a pixel, and the duplicate suppression then keeps or drops a
  # copy on one side only (with them on: 32 of 36 persons within 120 mm once in seven runs), so
  # the bounds measure the frames, not those steps. Raw frames keep them: equal inputs, equal
  # poses.
  sed -i -e 's/^  heatmap_refinement: {enabled: true}/  heatmap_refinement: {enabled: false}/' \
    -e 's/^  duplicates: {enabled: true}/  duplicates: {enabled: false}/' \
    "$tmp/split/inference.yaml" "$tmp/reference.yaml"
  grep -q "heatmap_refinement: {enabled: false}" "$tmp/split/inference.yaml" &&
    grep -q "heatmap_refinement: {enabled: false}" "$tmp/reference.yaml" ||
    fail "could not switch off the steps after the network"
fi
mh_setup 3
mh_node 3 inference "$tmp/split/inference.yaml" "$tmp"
pid_i=$MH_LAST_PID
mh_node 3 reference "$tmp/reference.yaml" "$tmp"
pid_r=$MH_LAST_PID
mh_node 1 capture-a "$tmp/split/capture-a.yaml" "$tmp"
pid_a=$MH_LAST_PID
mh_node 2 capture-b "$tmp/split/capture-b.yaml" "$tmp"
pid_b=$MH_LAST_PID
mh_status 3 "$tmp/split/inference.yaml" multihost 150 --cameras cam0,cam1,cam2,cam3,cam4 >/dev/null ||
  fail "the split rig never streamed"
# 24 frames of both rigs together: ~12 s at 1 set/s each. A daemon slower than the cameras
# (a sanitizer tree) infers only some of the sets, each daemon its own, so fewer are common:
# MH_SLOWDOWN times as many frames then.
frames=$((24 * MH_SLOWDOWN))
wait_s=$((180 * MH_SLOWDOWN))
mh_echo_poses 3 "$tmp/split/inference.yaml" "$frames" "$tmp/poses.jsonl" "$wait_s"
mh_wait_file_lines "$tmp/poses.jsonl" "$frames" "$MH_LAST_PID" "$wait_s" "$pid_i:inference" "$pid_r:reference" \
  "$pid_a:capture-a" "$pid_b:capture-b" || fail "no poses from the two daemons"
# A remote frame's stamp carries the offset estimate's bias, the one-way delay of its frames
# (2-3 ms for a raw frame in release, 54-75 ms under TSan): the stamps of one instant agree
# within 50 ms, MH_SLOWDOWN times that in a sanitizer tree (the sets are 1000 ms apart).
stamp_ms=$((50 * MH_SLOWDOWN))
if [[ "$encoding" == raw ]]; then
  "${MH_CHECK[@]}" compare "$tmp/poses.jsonl" "$tmp/poses.jsonl" --rig-a multihost \
    --rig-b reference --min-frames 6 --stamp-tolerance-ms "$stamp_ms" --same-persons \
    --max-mm 0.01 --min-fraction 1.0 ||
    fail "raw frames: the split rig's poses differ"
else
  "${MH_CHECK[@]}" compare "$tmp/poses.jsonl" "$tmp/poses.jsonl" --rig-a multihost \
    --rig-b reference --min-frames 6 --stamp-tolerance-ms "$stamp_ms" --max-mm 30 \
    --min-fraction 0.5 ||
    fail "jpeg frames: the split rig's typical pose is too far from the reference"
  "${MH_CHECK[@]}" compare "$tmp/poses.jsonl" "$tmp/poses.jsonl" --rig-a multihost \
    --rig-b reference --min-frames 6 --stamp-tolerance-ms "$stamp_ms" --max-mm 120 \
    --min-fraction 0.9 ||
    fail "jpeg frames: the split rig's poses are too far from the reference"
fi
echo "PASS: $encoding frames across hosts give the single-host poses"
