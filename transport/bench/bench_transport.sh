#!/usr/bin/env bash
# Transport benchmark: publish() cost (transport_publish_bench, if built), publish-to-receive
# latency and maximum sustained rate of the pose stream
# between two mvpctl processes on loopback, for 1, 10 and 100 persons per frame. Runs itself in a
# private network namespace (nothing leaves the machine). Not a test: numbers go to
# docs/performance.md with the machine they were measured on.
#
#   transport/bench/bench_transport.sh [build-dir]      (default: build)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$here/build}"
mvpctl="$build/mvpctl/mvpctl"
[[ -x "$mvpctl" ]] || { echo "bench_transport: $mvpctl not built" >&2; exit 1; }
# shellcheck source=../../scripts/lib/private_netns.sh
source "$here/scripts/lib/private_netns.sh"
private_netns "$@"

common=(--loopback --reliability reliable)
run() {  # persons rate count -> stats JSON
  local persons=$1 rate=$2 count=$3 topic="bench/p${1}_r${2}"
  "$mvpctl" stats "${common[@]}" --history "$count" --topic "$topic" --count "$count" \
      --duration 60 --timeout 30 --json > /tmp/bench_stats.$$ &
  local s=$!
  "$mvpctl" pub "${common[@]}" --history "$count" --topic "$topic" --synthetic \
      --persons "$persons" --rate "$rate" --count "$count" --publish-timeout-ms 1000 \
      --wait-subscribers 1 --quiet
  wait $s
  cat /tmp/bench_stats.$$
  rm -f /tmp/bench_stats.$$
}

bench="$build/transport/transport_publish_bench"
if [[ -x "$bench" ]]; then
  echo "# publish() cost to the caller (Google Benchmark; sub: 0 none, 1 best effort, 2 reliable)"
  "$bench" --benchmark_min_time=0.5
fi
echo "# $(date -u +%FT%TZ) $(uname -r) $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# latency at 30 Hz (reliable, 600 frames) and 1 kHz (reliable, 3000 frames)"
for p in 1 10 100; do
  echo "persons=$p rate=30   $(run "$p" 30 600)"
  echo "persons=$p rate=1000 $(run "$p" 1000 3000)"
done
echo "# maximum sustained rate: paced publishing for 2 s per step, reliable; sustained = no frame"
echo "# lost and >= 95 % of the target rate received"
for p in 1 10 100; do
  case $p in
    100) rates="500 1000 2000 4000" ;;
    *) rates="2000 5000 10000 20000" ;;
  esac
  for r in $rates; do
    echo "persons=$p rate=$r $(run "$p" "$r" $((r * 2)))"
  done
done
