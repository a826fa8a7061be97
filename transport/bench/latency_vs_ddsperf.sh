#!/usr/bin/env bash
# One-way latency of mvpd's pose stream beside Cyclone DDS's own figure, in one run, on the same
# loopback configuration and at the same rates: Cyclone's `ddsperf ping`/`pong` (round trip / 2,
# waitset and listener triggering) and `mvpctl pub` -> `mvpctl stats` (publish_ns stamped before
# dds_write, CLOCK_MONOTONIC at take in the other process). Runs itself in a private network
# namespace (nothing leaves the machine). Not a test: figures go to docs/performance.md with the
# machine and the load they were measured at.
#
#   transport/bench/latency_vs_ddsperf.sh [build-dir] [seconds-per-case]   (default: build, 10)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$here/build}"
secs="${2:-10}"
mvpctl="$build/mvpctl/mvpctl"
[[ -x "$mvpctl" ]] || { echo "latency_vs_ddsperf: $mvpctl not built" >&2; exit 1; }
command -v ddsperf > /dev/null || { echo "latency_vs_ddsperf: ddsperf not installed (cyclonedds-tools)" >&2; exit 1; }
# shellcheck source=../../scripts/lib/private_netns.sh
source "$here/scripts/lib/private_netns.sh"
private_netns "$@"
# The configuration `mvpctl --loopback` gives its participants (transport/src/options.cpp).
export CYCLONEDDS_URI='<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done
  wait 2> /dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT

# ddsperf ping prints, once a second, "... min X mean Y %50 Z %90 A %99 B max C cnt N" in µs
# (round trip); the median of the per-second p50s and p99s over the run, halved, is the one-way
# figure.
ddsperf_case() {  # rate size mode
  local rate=$1 size=$2 mode=$3
  ddsperf -D $((secs + 3)) pong "$mode" > "$tmp/pong" 2>&1 &
  local pong=$!
  pids+=("$pong")
  ddsperf -D "$secs" ping "$rate" size "$size" "$mode" > "$tmp/ping" 2>&1 || true
  kill "$pong" 2> /dev/null || true
  wait "$pong" 2> /dev/null || true
  python3 - "$tmp/ping" "$rate" "$size" "$mode" << 'EOF'
import re, statistics, sys
p50, p99, cnt = [], [], 0
for line in open(sys.argv[1]):
    m = re.search(r" 50% +([\d.]+)us .* 99% +([\d.]+)us .*cnt +(\d+)", line)
    if m:
        p50.append(float(m.group(1))); p99.append(float(m.group(2))); cnt += int(m.group(3))
if not p50:
    print(f"ddsperf {sys.argv[4]:8s} {sys.argv[2]:>6s} size {sys.argv[3]:>5s}: no latency lines"); sys.exit(0)
print(f"ddsperf {sys.argv[4]:8s} {sys.argv[2]:>6s} size {sys.argv[3]:>5s}: one-way p50 {statistics.median(p50)/2:7.1f} us"
      f"  p99 {statistics.median(p99)/2:7.1f} us  ({cnt} round trips)")
EOF
}

mvpd_case() {  # rate persons
  local rate=$1 persons=$2 count=$(($1 * secs)) topic="lat/p${2}_r${1}"
  "$mvpctl" stats --loopback --reliability reliable --history 1 --topic "$topic" \
    --count "$count" --duration $((secs + 5)) --timeout 30 --json > "$tmp/stats" &
  local s=$!
  "$mvpctl" pub --loopback --reliability reliable --history 1 --topic "$topic" --synthetic \
    --persons "$persons" --rate "$rate" --count "$count" --wait-subscribers 1 --quiet
  wait "$s"
  python3 - "$tmp/stats" "$rate" "$persons" << 'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
print(f"mvpd    pub/stats {sys.argv[2]:>4s}Hz persons {sys.argv[3]:>3s}: one-way p50 {d['transit_p50_ms']*1000:7.1f} us"
      f"  p99 {d['transit_p99_ms']*1000:7.1f} us  ({d['frames']} frames)")
EOF
}

echo "# $(date -u +%FT%TZ) $(uname -r) $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $secs s per case"
for rate in 30 1000; do
  ddsperf_case "${rate}Hz" 1600 waitset
  ddsperf_case "${rate}Hz" 1600 listener
  mvpd_case "$rate" 1
  mvpd_case "$rate" 10
done
echo "# load after: $(cut -d' ' -f1-3 /proc/loadavg)"
