#!/usr/bin/env bash
# A link too slow for the frames ("a slow inference node must never stall a capture
# node: drops are counted on both sides"): the inference host's link is limited to 4 Mbit/s with
# a token bucket (tc tbf, which this kernel has, unlike netem), a quarter of what the five JPEG
# cameras send (~18 Mbit/s). The capture nodes' cameras keep their 10 fps (their status, >= 8 fps),
# the inference node counts the lost frames as drops of its cameras and keeps running; with the
# limit removed every camera streams again and poses flow. Catches: a capture node that blocks
# on a slow reader (reliable QoS without a bounded history or publish timeout), losses that go
# uncounted, and an inference node that does not recover when the link does.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cfg="$examples/multihost"
all=cam0,cam1,cam2,cam3,cam4
mh_setup 3
mh_node 3 inference "$cfg/inference.yaml" "$tmp"
pid_i=$MH_LAST_PID
mh_node 1 capture-a "$cfg/capture-a.yaml" "$tmp"
pid_a=$MH_LAST_PID
mh_node 2 capture-b "$cfg/capture-b.yaml" "$tmp"
pid_b=$MH_LAST_PID
mh_status 3 "$cfg/inference.yaml" multihost 120 --cameras "$all" >"$tmp/before.json" ||
  fail "the rig never streamed"
before="$("$MH_PYTHON" -c 'import json,sys; print(sum(c["drops"] for c in json.loads(open(sys.argv[1]).read().splitlines()[-1])["cameras"]))' "$tmp/before.json")"

mh_shape 3 rate 4mbit burst 64kb latency 50ms || fail "tc tbf could not be applied"
grep -q tbf <<<"$(ip netns exec "$(mh_bridge_ns)" tc qdisc show dev "$(mh_bridge_port 3)")" ||
  fail "the rate limit is not on the link"
# Drops grow at the inference node (sequence gaps)...
# (the cameras may also turn lost for a while: states are not checked here).
mh_status 3 "$cfg/inference.yaml" multihost 60 --cameras "$all" --any-state \
  --drops-above $((before + 20)) >"$tmp/slow.json" ||
  fail "no drops counted at the inference node behind a 4 Mbit/s link"
# ... while the capture nodes keep grabbing at their rate.
mh_status 1 "$cfg/capture-a.yaml" capture-a 30 --cameras cam0,cam1,cam2 --min-fps 8 >/dev/null ||
  fail "capture-a slowed down behind the slow link"
mh_status 2 "$cfg/capture-b.yaml" capture-b 30 --cameras cam3,cam4 --min-fps 8 >/dev/null ||
  fail "capture-b slowed down behind the slow link"
for p in "$pid_i:inference" "$pid_a:capture-a" "$pid_b:capture-b"; do
  mh_running "${p%%:*}" || fail "${p#*:} died behind the slow link"
done

mh_shape 3 off
mh_status 3 "$cfg/inference.yaml" multihost 90 --cameras "$all" >/dev/null ||
  fail "the cameras did not stream again after the limit was removed"
mh_echo_poses 3 "$cfg/inference.yaml" 5 "$tmp/after.jsonl" 120
mh_wait_file_lines "$tmp/after.jsonl" 5 "$MH_LAST_PID" 120 "$pid_i:inference" ||
  fail "no poses after the limit was removed"
echo "PASS: 4 Mbit/s link: drops counted ($(grep -o '"drops": [0-9]*' "$tmp/slow.json" | awk '{s+=$2} END {print s}') at the inference node), capture nodes at full rate, recovery"
