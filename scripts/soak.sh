#!/usr/bin/env bash
# Soak run of the daemon (not part of the test suite): mvpd on a rig (default: the demo) for
# MINUTES minutes inside a private network namespace, sampling its resident memory every 10 s
# and measuring the pose stream with `mvpctl stats` once a minute. Prints one line per sample
# and a summary: flat memory and steady latency are what to look for.
#
#   scripts/soak.sh [MINUTES] [RIG.yaml]        (as root: it creates a network namespace)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
minutes="${1:-5}"
rig="${2:-$here/config/examples/demo.yaml}"
build="${MVPD_BUILD_DIR:-$here/build}"

if [[ "${MVPD_IN_NETNS:-0}" != "1" ]]; then
  exec unshare -n env MVPD_IN_NETNS=1 "$0" "$@"
fi
ip link set lo up
ip link set lo multicast on

log="$(mktemp /tmp/mvpd-soak-XXXXXX.log)"
"$build/service/mvpd" --config "$rig" >"$log" 2>&1 &
pid=$!
trap 'kill -TERM $pid 2>/dev/null; wait $pid 2>/dev/null || true' EXIT
domain=$(awk '/domain:/ {gsub(/[^0-9]/, "", $2); print $2; exit}' "$rig")
domain="${domain:-0}"
echo "soak: mvpd pid $pid, rig $rig, $minutes min, log $log"
start=$(date +%s)
end=$((start + minutes * 60))
next_stats=$((start + 60))
printf '%8s %10s %s\n' "t_s" "rss_MiB" "stream"
while (( $(date +%s) < end )); do
  kill -0 "$pid" 2>/dev/null || { echo "soak: mvpd died"; tail -20 "$log"; exit 1; }
  now=$(date +%s)
  rss_kb=$(awk '/VmRSS/ {print $2}' "/proc/$pid/status")
  stream=""
  if (( now >= next_stats )); then
    stream=$("$build/service/mvpctl" stats --domain "$domain" --duration 20 --timeout 60 \
               --reliability reliable --history 8 --json 2>/dev/null || echo '{"error": "no frames"}')
    next_stats=$((now + 60))
  fi
  printf '%8d %10.1f %s\n' $((now - start)) "$(awk -v k="$rss_kb" 'BEGIN {print k / 1024}')" "$stream"
  sleep 10
done
grep "health:" "$log" | tail -1
kill -TERM "$pid"
t0=$(date +%s%N)
rc=0
wait "$pid" || rc=$?
echo "soak: mvpd exited $rc, $(( ($(date +%s%N) - t0) / 1000000 )) ms after SIGTERM"
trap - EXIT
