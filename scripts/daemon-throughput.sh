#!/usr/bin/env bash
# Demo daemon throughput (docs/performance.md): runs mvpd on config/examples/demo.yaml
# with its five synthetic cameras at --fps (default 30), --precision fp32|bf16, for --seconds
# (default 40), in a private network namespace, and prints the last health line (inference
# sets/s, stage and end-to-end latency p50/p99). The daemon is stopped on exit, also when
# interrupted.
#   scripts/daemon-throughput.sh [--fps N] [--precision fp32|bf16] [--seconds S] [--build DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
# shellcheck source=lib/private_netns.sh
source "$here/scripts/lib/private_netns.sh"
private_netns "$@"
fps=30 precision=fp32 seconds=40 build="$here/build"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --fps) fps=$2; shift 2 ;;
    --precision) precision=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) echo "daemon-throughput: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
examples="$here/config/examples"
rig=$(mktemp "$examples/.throughput-XXXXXX.yaml")  # beside demo.yaml: its relative paths hold
log=$(mktemp /tmp/daemon-throughput.XXXXXX.log)
pid=
cleanup() {
  [[ -n "$pid" ]] && kill "$pid" 2> /dev/null && wait "$pid" 2> /dev/null || true
  rm -f "$rig" "$log"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
sed -e "s/fps: 10}/fps: $fps}/" -e "s/^  device: cpu$/  device: cpu\n  precision: $precision/" \
  "$examples/demo.yaml" > "$rig"
"$build/service/mvpd" --config "$rig" > "$log" 2>&1 &
pid=$!
sleep "$seconds"
grep "health:" "$log" | tail -1 || { tail -5 "$log" >&2; exit 1; }
