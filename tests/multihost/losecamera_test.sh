#!/usr/bin/env bash
# One camera of five lost while the demo runs (the capture node that carries only cam4 is
# killed): the inference node runs the model on the four views that still come
# (sync.incomplete: partial) and its stream keeps the synthetic people. The demo's split is
# rearranged for it (cam0-cam3 on capture-a, cam4 alone on capture-c), written to the test's
# scratch directory. Catches: a lost camera that stops the pose stream (no frame set without it),
# one fed to the model as a black image, and one whose loss empties the stream of its people.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
mh="$examples/multihost"
# Absolute paths: the configs are read from $tmp.
absolute() { sed -e "s#\.\./#$examples/#g" -e "s#cyclonedds_xml: cyclonedds.xml#cyclonedds_xml: $mh/cyclonedds.xml#" "$1"; }
absolute "$mh/capture-a.yaml" |
  sed -e 's#^\(  - {name: cam2, .*\)$#\1\n  - {name: cam3, source: {type: synthetic, persons: 3, seed: 7, fps: 10}, calibration: {file: '"$examples"'/synthetic-5cam.yaml}}#' \
    >"$tmp/capture-a.yaml"
absolute "$mh/capture-b.yaml" | sed -e 's/name: capture-b/name: capture-c/' -e '/name: cam3,/d' \
  >"$tmp/capture-c.yaml"
absolute "$mh/inference.yaml" |
  sed -e 's/rig: capture-b, camera: cam3/rig: capture-a, camera: cam3/' \
    -e 's/rig: capture-b, camera: cam4/rig: capture-c, camera: cam4/' >"$tmp/inference.yaml"
grep -q 'incomplete: partial' "$tmp/inference.yaml" || fail "inference.yaml does not run on partial sets"
"$MH_MVPCTL" config check "$tmp/capture-a.yaml" "$tmp/capture-c.yaml" "$tmp/inference.yaml" \
  >"$tmp/check.out" 2>&1 || fail "the rearranged split does not validate: $(cat "$tmp/check.out")"

mh_setup 3
mh_node 3 inference "$tmp/inference.yaml" "$tmp"
pid_i=$MH_LAST_PID
mh_node 1 capture-a "$tmp/capture-a.yaml" "$tmp"
mh_node 2 capture-c "$tmp/capture-c.yaml" "$tmp"
pid_c=$MH_LAST_PID
mh_status 3 "$tmp/inference.yaml" multihost 120 --cameras cam0,cam1,cam2,cam3,cam4 >/dev/null ||
  fail "the rig never streamed"

# persons per frame over N frames of the tracked stream (at least MIN on average); with a third
# file, also how many of its track ids (the frames before the loss) are still in the stream
# (at least KEPT)
persons_per_frame() {
  "$MH_PYTHON" - "$@" <<'PY'
import json, sys
def read(path):
    return [json.loads(l) for l in open(path) if l.strip()]
frames = read(sys.argv[1])
persons = [len(f["persons"]) for f in frames]
mean = sum(persons) / max(1, len(persons))
ids = {p["id"] for f in frames for p in f["persons"]}
ok = len(frames) >= 10 and mean >= float(sys.argv[2])
kept = ""
if len(sys.argv) > 4:
    before = {p["id"] for f in read(sys.argv[3]) for p in f["persons"]}
    ok = ok and len(ids & before) >= int(sys.argv[4])
    kept = f", {len(ids & before)} of them from before"
print(f"{len(frames)} frames, {mean:.2f} persons per frame: {persons}; ids {sorted(ids)}{kept}")
sys.exit(0 if ok else 1)
PY
}
mh_echo_poses 3 "$tmp/inference.yaml" 10 "$tmp/before.jsonl" 120
mh_wait_file_lines "$tmp/before.jsonl" 10 "$MH_LAST_PID" 120 "$pid_i:inference" ||
  fail "no poses with every camera"
echo "all five views: $(persons_per_frame "$tmp/before.jsonl" 0)"

kill -KILL "$pid_c"
wait "$pid_c" 2>/dev/null || true
mh_status 3 "$tmp/inference.yaml" multihost 60 --cameras cam0,cam1,cam2,cam3 --lost cam4 \
  >/dev/null || fail "cam4 not reported lost after capture-c died"
mh_echo_poses 3 "$tmp/inference.yaml" 10 "$tmp/during.jsonl" 120
mh_wait_file_lines "$tmp/during.jsonl" 10 "$MH_LAST_PID" 120 "$pid_i:inference" ||
  fail "no poses after cam4 was lost"
# Three synthetic people walk in the demo. With cam4 lost the stream keeps about three of them
# (3.0 persons per frame and the same three ids in a run beside a training job; 1.9 on a loaded
# machine with an older model): at least 1.5 on average, and at least two of the people keep
# the track ids they had with five views (a loss that reset the tracker would give new ones).
out="$(persons_per_frame "$tmp/during.jsonl" 1.5 "$tmp/before.jsonl" 2)" ||
  fail "cam4 lost, the stream lost its people: $out"
echo "cam4 lost: $out"
mh_running "$pid_i" || fail "the inference node died"
echo "PASS: cam4 lost, the stream kept its people"
