#!/usr/bin/env bash
# A capture node that disappears and comes back, on the demo's three hosts: capture-b is killed
# (SIGKILL, no goodbye on DDS); the inference node's status turns cam3 and cam4 lost and the rig
# degraded while cam0-cam2 keep streaming and the node keeps running; while capture-b is gone
# poses of the three remaining views keep flowing; a new capture-b is
# started and its cameras stream again, poses flow again, and the inference node is the same
# process throughout. Catches: a lost remote node that stalls or crashes the inference node or
# stops its pose stream, one that goes unnoticed in the status, and a return that needs an
# inference restart.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cfg="$examples/multihost"
mh_setup 3
mh_node 3 inference "$cfg/inference.yaml" "$tmp"
pid_i=$MH_LAST_PID
mh_node 1 capture-a "$cfg/capture-a.yaml" "$tmp"
mh_node 2 capture-b "$cfg/capture-b.yaml" "$tmp"
pid_b=$MH_LAST_PID
all=cam0,cam1,cam2,cam3,cam4
mh_status 3 "$cfg/inference.yaml" multihost 120 --cameras "$all" >/dev/null ||
  fail "the rig never streamed"

kill -KILL "$pid_b"
wait "$pid_b" 2>/dev/null || true
mh_status 3 "$cfg/inference.yaml" multihost 60 --cameras cam0,cam1,cam2 --lost cam3,cam4 \
  >"$tmp/lost.json" || fail "cam3 and cam4 not reported lost after capture-b died"
mh_running "$pid_i" || fail "the inference node died with capture-b"
# Two of five cameras lost: the inference node runs the model on the three that still come
# (sync.incomplete: partial), so poses keep flowing (how many people they hold is the model's
# matter: losecamera_test.sh, docs/performance.md).
mh_echo_poses 3 "$cfg/inference.yaml" 10 "$tmp/during.jsonl" 120
mh_wait_file_lines "$tmp/during.jsonl" 10 "$MH_LAST_PID" 120 "$pid_i:inference" ||
  fail "no poses while capture-b was gone"

mh_node 2 capture-b2 "$cfg/capture-b.yaml" "$tmp"
pid_b2=$MH_LAST_PID
mh_status 3 "$cfg/inference.yaml" multihost 90 --cameras "$all" >"$tmp/back.json" ||
  fail "capture-b's cameras did not come back"
mh_running "$pid_i" || fail "the inference node died"
"$MH_PYTHON" - "$tmp/back.json" "$pid_b2" <<'PY' || fail "the status does not name the new capture-b"
import json, sys
s = json.loads(open(sys.argv[1]).read().splitlines()[-1])
pids = {c["name"]: c.get("source", {}).get("pid") for c in s["cameras"]}
assert pids["cam3"] == int(sys.argv[2]) and pids["cam4"] == int(sys.argv[2]), pids
PY
mh_echo_poses 3 "$cfg/inference.yaml" 5 "$tmp/after.jsonl" 120
mh_wait_file_lines "$tmp/after.jsonl" 5 "$MH_LAST_PID" 120 "$pid_i:inference" ||
  fail "no poses after capture-b came back"
mh_running "$pid_i" || fail "the inference node restarted"
echo "PASS: capture-b lost and back, inference node $pid_i ran throughout"
