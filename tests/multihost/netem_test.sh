#!/usr/bin/env bash
# Delay and loss on a link (tc netem): 20 ms +- 5 ms delay and 1 % packet loss on the bridge
# port of the inference host (what the bridge sends it), so every frame from both capture nodes
# crosses it. The rig must keep producing poses with every
# camera streaming (lost fragments cost frames, counted as drops, never a stall). Kernels without
# sch_netem (tc: "Specified qdisc kind is unknown") skip with that message (exit 77).
# Catches: QoS that stalls on loss (reliable frames with unbounded retransmits), sets that never
# complete when one node's frames arrive late, and a netem that silently did not apply.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
if ! why="$(mh_netem_available 2>&1)"; then
  echo "SKIP: this kernel has no netem qdisc (sch_netem): ${why:-tc netem failed}" >&2
  exit $MH_SKIP
fi
cfg="$examples/multihost"
mh_setup 3
mh_node 3 inference "$cfg/inference.yaml" "$tmp"
pid_i=$MH_LAST_PID
mh_node 1 capture-a "$cfg/capture-a.yaml" "$tmp"
pid_a=$MH_LAST_PID
mh_node 2 capture-b "$cfg/capture-b.yaml" "$tmp"
pid_b=$MH_LAST_PID
mh_status 3 "$cfg/inference.yaml" multihost 120 --cameras cam0,cam1,cam2,cam3,cam4 >/dev/null ||
  fail "the rig never streamed"
mh_netem 3 delay 20ms 5ms loss 1% || fail "netem could not be applied"
grep -q netem <<<"$(ip netns exec "$(mh_bridge_ns)" tc qdisc show dev "$(mh_bridge_port 3)")" ||
  fail "netem is not on the link"
mh_echo_poses 3 "$cfg/inference.yaml" 10 "$tmp/poses.jsonl" 150
mh_wait_file_lines "$tmp/poses.jsonl" 10 "$MH_LAST_PID" 150 "$pid_i:inference" "$pid_a:capture-a" \
  "$pid_b:capture-b" || fail "no poses with delay and loss on the link"
mh_status 3 "$cfg/inference.yaml" multihost 60 --cameras cam0,cam1,cam2,cam3,cam4 >"$tmp/status.json" ||
  fail "not every camera streams with delay and loss"
"${MH_CHECK[@]}" poses "$tmp/poses.jsonl" --rig multihost --frames 10 || fail "poses under netem"
echo "PASS: poses and streaming cameras with 20 ms delay and 1 % loss"
