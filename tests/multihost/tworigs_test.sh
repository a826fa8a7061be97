#!/usr/bin/env bash
# Two rigs on one network: two capture+inference sets with different rig names in the
# same three namespaces and DDS domain (host 1: capture-a1 and capture-a2, host 2: capture-b1 and
# capture-b2, host 3: multihost1 and multihost2). Rig 1 films the demo's three people, rig 2 one
# other person (persons 1, seed 11), so each inference node's poses show which frames it used.
# Each inference node's status lists only its own five cameras, each from its own capture node
# (source pid), and its poses hold its own scene: ~3 persons per frame for rig 1, ~1 for rig 2.
# Catches: an inference node that takes another rig's frames of a camera with the same name
# (the frames topic is shared and keyed by rig and camera), a crash on frames of unlisted
# cameras, and statuses or poses mixed between rigs.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
mh_rig_variants "$examples/multihost" "$tmp/r1" --suffix 1 --http-port 9471
mh_rig_variants "$examples/multihost" "$tmp/r2" --suffix 2 --http-port 9472 --persons 1 --seed 11
mh_setup 3
declare -A pid
for r in 1 2; do
  mh_node 3 "inference$r" "$tmp/r$r/inference.yaml" "$tmp"
  pid[i$r]=$MH_LAST_PID
  mh_node 1 "capture-a$r" "$tmp/r$r/capture-a.yaml" "$tmp"
  pid[a$r]=$MH_LAST_PID
  mh_node 2 "capture-b$r" "$tmp/r$r/capture-b.yaml" "$tmp"
  pid[b$r]=$MH_LAST_PID
done
all=cam0,cam1,cam2,cam3,cam4
for r in 1 2; do
  mh_status 3 "$tmp/r$r/inference.yaml" "multihost$r" 150 --cameras "$all" >"$tmp/status$r.json" ||
    fail "rig $r's inference node never streamed all five cameras"
  "$MH_PYTHON" - "$tmp/status$r.json" "${pid[a$r]}" "${pid[b$r]}" <<'PY' || fail "rig $r's cameras come from the wrong nodes"
import json, sys
s = json.loads(open(sys.argv[1]).read().splitlines()[-1])
a, b = int(sys.argv[2]), int(sys.argv[3])
got = {c["name"]: c.get("source", {}).get("pid") for c in s["cameras"]}
want = {"cam0": a, "cam1": a, "cam2": a, "cam3": b, "cam4": b}
assert got == want, f"rig {s['rig']}: camera sources {got}, expected {want}"
PY
done
# Both inference nodes publish on the one pose topic: one subscriber gets both rigs' frames,
# told apart by the rig name in each frame (what a client of one rig filters on).
mh_echo_poses 3 "$tmp/r1/inference.yaml" 30 "$tmp/poses.jsonl" 240
mh_wait_file_lines "$tmp/poses.jsonl" 30 "$MH_LAST_PID" 240 "${pid[i1]}:inference1" \
  "${pid[i2]}:inference2" || fail "no poses from the two rigs"
for r in 1 2; do
  grep "\"rig\": \"multihost$r\"" "$tmp/poses.jsonl" >"$tmp/own$r.jsonl" ||
    fail "no pose frame of rig $r among 30"
done
# Rig 1's ~15 frames are seconds of the wall-clock demo scene: the default 3 +- 1.5. Rig 2's one
# person is tracked steadily (a 400-frame replay: one person in every frame but the first), so
# +- 1 keeps the rigs apart.
"${MH_CHECK[@]}" poses "$tmp/own1.jsonl" --rig multihost1 --frames 5 --people 3 --warmup 0 ||
  fail "rig 1's poses are not its three people"
"${MH_CHECK[@]}" poses "$tmp/own2.jsonl" --rig multihost2 --frames 5 --people 1 --warmup 0 \
  --tolerance 1.0 ||
  fail "rig 2's poses are not its one person"
for k in "${!pid[@]}"; do mh_running "${pid[$k]}" || fail "node $k died"; done
echo "PASS: two rigs on one network, each with its own cameras and people"
