#!/usr/bin/env bash
# The multi-host demo on one machine (docs/multihost.md): three "hosts" as network namespaces
# joined through a bridge namespace (scripts/lib/netns.sh), the demo's five synthetic cameras
# split 3 + 2 across two capture nodes, the demo model on an inference node:
#
#   host 1: mvpd --config config/examples/multihost/capture-a.yaml   (cam0-cam2)
#   host 2: mvpd --config config/examples/multihost/capture-b.yaml   (cam3-cam4)
#   host 3: mvpd --config config/examples/multihost/inference.yaml   (the five as source: dds)
#
# Writes DIR/poses.jsonl (N pose frames of the inference node as `mvpctl echo --json` prints
# them), DIR/status.json (one status of the inference node as `mvpctl echo --status --json`
# prints it, taken once every camera of both capture nodes shows frames) and the nodes' logs
# DIR/*.log; then removes the namespaces, also on Ctrl-C, SIGTERM or an error. Needs root and a
# build (scripts/setup.sh). Nothing reaches a real network: the addresses (10.218.0.0/24) exist
# only inside the namespaces.
#
#   sudo scripts/multihost-demo.sh [--frames N] [--out DIR] [--encoding jpeg|raw] [--timeout S]
#
# Exit 0 on success; 1 with a message naming the node or the missing frames on failure; 2 on bad
# arguments.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=lib/netns.sh
source "$here/lib/netns.sh"
# shellcheck source=lib/multihost.sh
source "$here/lib/multihost.sh"

frames=20
out=""
encoding=""
timeout_s=240
usage() {
  sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'
}
while [[ $# -gt 0 ]]; do
  case "$1" in
    --frames) frames="${2:-}"; shift 2 || true ;;
    --out) out="${2:-}"; shift 2 || true ;;
    --encoding) encoding="${2:-}"; shift 2 || true ;;
    --timeout) timeout_s="${2:-}"; shift 2 || true ;;
    -h | --help) usage; exit 0 ;;
    *) echo "multihost-demo: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if ! [[ "$frames" =~ ^[0-9]+$ ]] || ((frames < 1 || frames > 100000)); then
  echo "multihost-demo: --frames must be a number in 1..100000, not '$frames'" >&2
  exit 2
fi
if ! [[ "$timeout_s" =~ ^[0-9]+$ ]] || ((timeout_s < 10)); then
  echo "multihost-demo: --timeout must be a number of seconds >= 10, not '$timeout_s'" >&2
  exit 2
fi
if [[ -n "$encoding" && "$encoding" != jpeg && "$encoding" != raw ]]; then
  echo "multihost-demo: --encoding must be jpeg or raw, not '$encoding'" >&2
  exit 2
fi
if [[ $EUID -ne 0 ]]; then
  echo "multihost-demo: needs root (it creates network namespaces): run it with sudo" >&2
  exit 1
fi
[[ -n "$out" ]] || out="$(mktemp -d /tmp/mvpd-multihost.XXXXXX)"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
rm -f "$out/poses.jsonl" "$out/status.json"
mh_check_binaries

configs="$MH_SOURCE_DIR/config/examples/multihost"
if [[ -n "$encoding" ]]; then
  # The shipped files with another frame encoding (and absolute paths), beside the output.
  mh_rig_variants "$configs" "$out/config" --encoding "$encoding"
  configs="$out/config"
fi

mh_install_traps
mh_setup 3
echo "multihost-demo: hosts $(mh_host_ns 1) (capture-a, $(mh_host_addr 1))," \
  "$(mh_host_ns 2) (capture-b, $(mh_host_addr 2)), $(mh_host_ns 3) (inference, $(mh_host_addr 3))"

mh_node 3 inference "$configs/inference.yaml" "$out"
pid_i=$MH_LAST_PID
mh_node 1 capture-a "$configs/capture-a.yaml" "$out"
pid_a=$MH_LAST_PID
mh_node 2 capture-b "$configs/capture-b.yaml" "$out"
pid_b=$MH_LAST_PID
nodes=("$pid_a:capture-a" "$pid_b:capture-b" "$pid_i:inference")

fail() {
  local log
  mh_err "$1"
  for log in capture-a capture-b inference echo; do
    echo "  $out/$log.log:" >&2
    mh_log_tail "$out/$log.log"
  done
  exit 1
}

# The pose stream of the inference node, received on its own host.
ip netns exec "$(mh_host_ns 3)" "$MH_MVPCTL" echo --json --count "$frames" --timeout "$timeout_s" \
  --config "$configs/inference.yaml" >"$out/poses.jsonl" 2>"$out/echo.log" &
pid_echo=$!
MH_PIDS+=("$pid_echo")
mh_wait_file_lines "$out/poses.jsonl" "$frames" "$pid_echo" "$timeout_s" "${nodes[@]}" ||
  fail "no $frames pose frames from the inference node"
wait "$pid_echo" 2>/dev/null || true

# Every camera of both capture nodes shows frames, as the inference node and the nodes see them.
mh_status 3 "$configs/inference.yaml" multihost 60 --cameras cam0,cam1,cam2,cam3,cam4 \
  --out "$out/status.json" >/dev/null || fail "the inference node's status is not all streaming"
mh_status 1 "$configs/capture-a.yaml" capture-a 30 --cameras cam0,cam1,cam2 >/dev/null ||
  fail "capture-a's status is not all streaming"
mh_status 2 "$configs/capture-b.yaml" capture-b 30 --cameras cam3,cam4 >/dev/null ||
  fail "capture-b's status is not all streaming"
for node in "${nodes[@]}"; do
  mh_running "${node%%:*}" || fail "node ${node#*:} died"
done

"${MH_CHECK[@]}" poses "$out/poses.jsonl" --rig multihost --frames "$frames" ||
  fail "the poses do not hold the synthetic people"
echo "multihost-demo: $frames pose frames in $out/poses.jsonl, status in $out/status.json:"
"$MH_PYTHON" -c 'import json,sys
s=json.load(open(sys.argv[1]))
for c in s["cameras"]:
    src=c.get("source",{})
    print("  %s: %s, %d frames, %.1f fps, from %s pid %s, clock offset %s ms" % (c["name"],
        c.get("state","?"), c["frames"], c["fps"], src.get("host","?"), src.get("pid","?"),
        c.get("clock_offset_ms","?")))' "$out/status.json"
