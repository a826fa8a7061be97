#!/usr/bin/env bash
# Soak run of the daemon (not part of the test suite, see docs/reliability.md#soak).
# Two phases on scripts/lib/netns.sh's private namespaces (nothing reaches a real network):
#
#   steady  the demo daemon (config/examples/demo.yaml, camera previews on) for STEADY minutes
#           with the viewer (`mvpctl view` and an event-stream client reading /events) and a
#           reliable subscriber (`mvpctl stats`) attached the whole time;
#   flap    the demo rig split across hosts (docs/multihost.md: cam0-cam3 on capture node a,
#           cam4 alone on capture node b) for FLAP minutes, viewer and subscriber again on the
#           inference node; every PERIOD seconds node b is killed (SIGKILL: the camera is
#           unplugged) and started again PERIOD/2 later; the inference node gets SIGHUP every
#           HUP seconds.
#
# Every 10 s each long-lived process's resident memory, open file descriptors and threads are
# sampled (DIR/<phase>.samples.tsv). At the end scripts/lib/soak_report.py prints, per phase,
# the drift of those, the subscriber's sequence gaps, the latency's slope (a second subscriber's
# line per minute), the viewer's events and, for the flapping
# camera, the time from each restart of node b to the inference node's "camera 'cam4':
# reconnected" (DIR/report.json), and exits 1 when a goal is missed: memory not flat (the last
# 10 minutes' median more than 5 % or 8 MiB above the first 10 minutes' after the warm-up), file
# descriptors or threads growing, a sequence gap, a recovery over 2 s, a lost SIGHUP, or a process
# that died.
#
#   sudo scripts/soak.sh [--steady-minutes 60] [--flap-minutes 15] [--period 30] [--hup 60]
#                        [--out DIR]
#
# Needs root (namespaces) and a release build (scripts/setup.sh, or MH_BUILD_DIR=<build dir>).
# Exit 0 when every goal holds, 1 when one is missed or a node dies, 2 on bad arguments.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=lib/netns.sh
source "$here/lib/netns.sh"
# shellcheck source=lib/multihost.sh
source "$here/lib/multihost.sh"

steady_min=60
flap_min=15
period=30
hup=60
out=""
usage() { sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//'; }
number() {
  [[ "$2" =~ ^[0-9]+$ ]] || { echo "soak: $1 must be a whole number, not '$2'" >&2; exit 2; }
}
while [[ $# -gt 0 ]]; do
  case "$1" in
    --steady-minutes) steady_min="${2:-}"; shift 2 || true ;;
    --flap-minutes) flap_min="${2:-}"; shift 2 || true ;;
    --period) period="${2:-}"; shift 2 || true ;;
    --hup) hup="${2:-}"; shift 2 || true ;;
    --out) out="${2:-}"; shift 2 || true ;;
    -h | --help) usage; exit 0 ;;
    *) echo "soak: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
number --steady-minutes "$steady_min"
number --flap-minutes "$flap_min"
number --period "$period"
number --hup "$hup"
if ((period < 6)); then
  echo "soak: --period must be at least 6 s (the loss timeout is 1 s), not $period" >&2
  exit 2
fi
if ((hup < 5)); then
  echo "soak: --hup must be at least 5 s, not $hup" >&2
  exit 2
fi
if [[ $EUID -ne 0 ]]; then
  echo "soak: needs root (it creates network namespaces): run it with sudo" >&2
  exit 1
fi
mh_check_binaries
[[ -n "$out" ]] || out="$(mktemp -d /tmp/mvpd-soak.XXXXXX)"
mkdir -p "$out/config"
out="$(cd "$out" && pwd)"
examples="$MH_SOURCE_DIR/config/examples"
view_port=18080
preview='  preview: {enabled: true, rate_hz: 2, width: 320, quality: 70}'

# The steady rig: the demo as one process, previews on.
mh_reference_rig "$out/config/demo.yaml" demo
sed -i -e "s#^service:\$#service:\\n${preview}#" "$out/config/demo.yaml"
# The flapping rig: the multi-host demo with cam3 moved to node a, so node b holds cam4 alone.
mh_rig_variants "$examples/multihost" "$out/config/split"
split="$out/config/split"
sed -i -e 's#^  - {name: cam2, \(.*\)$#  - {name: cam2, \1\n  - {name: cam3, \1#' \
  "$split/capture-a.yaml"
sed -i -e '/^  - {name: cam3,/d' "$split/capture-b.yaml"
sed -i -e 's#rig: capture-b, camera: cam3#rig: capture-a, camera: cam3#' \
  -e "s#^service:\$#service:\\n${preview}#" "$split/inference.yaml"
grep -q 'name: cam3' "$split/capture-a.yaml" && ! grep -q 'name: cam3' "$split/capture-b.yaml" &&
  grep -q 'rig: capture-a, camera: cam3' "$split/inference.yaml" ||
  { echo "soak: could not derive the flapping rig from $examples/multihost" >&2; exit 1; }

mh_install_traps
mh_setup 3
echo "soak: steady ${steady_min} min, flap ${flap_min} min (period ${period} s, SIGHUP every" \
  "${hup} s), output in $out"

# One line per process every 10 s: phase, unix time, name, pid, RSS KiB, fds, threads.
sampler() {
  local phase="$1" file="$2"
  shift 2
  local p name pid rss fds thr
  while :; do
    for p in "$@"; do
      name="${p%%:*}"
      pid="${p#*:}"
      [[ "$pid" =~ ^[0-9]+$ ]] || pid="$(cat "$pid" 2>/dev/null || true)"
      [[ -n "$pid" && -r "/proc/$pid/status" ]] || continue
      rss=$(awk '/^VmRSS/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
      thr=$(awk '/^Threads/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
      fds=$(find "/proc/$pid/fd" -mindepth 1 -maxdepth 1 2>/dev/null | wc -l)
      [[ -n "$rss" ]] && printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$phase" "$(date +%s)" "$name" \
        "$pid" "$rss" "$fds" "$thr" >>"$file"
    done
    sleep 10
  done
}

# The viewer and a reliable subscriber on HOST for CONFIG, measuring for SECONDS.
attach() {
  local phase="$1" host="$2" config="$3" seconds="$4"
  mh_spawn "$host" "$out/$phase.view.log" "$MH_MVPCTL" view --config "$config" \
    --listen "127.0.0.1:$view_port"
  pid_view=$MH_LAST_PID
  mh_spawn "$host" "$out/$phase.events.jsonl" "$MH_PYTHON" "$here/lib/soak_report.py" events \
    "http://127.0.0.1:$view_port/events" --every 60 --seconds "$((seconds + 600))"
  pid_events=$MH_LAST_PID
  mh_spawn "$host" "$out/$phase.stats.json" "$MH_MVPCTL" stats --config "$config" \
    --duration "$seconds" --timeout 300 --reliability reliable --history 8 --json
  pid_stats=$MH_LAST_PID
  # A second subscriber printing a line per minute (capture->receipt p50/p99): the latency slope.
  mh_spawn "$host" "$out/$phase.latency.log" "$MH_MVPCTL" stats --config "$config" \
    --duration "$seconds" --timeout 300 --interval 60
  pid_latency=$MH_LAST_PID
}

# Stops the viewer's processes and the subscriber (which has printed its summary by then).
detach() {
  local phase="$1"
  for ((i = 0; i < 600 && $(kill -0 "$pid_stats" 2>/dev/null && echo 1 || echo 0); i++)); do
    sleep 1
  done
  mh_stop "$pid_stats" 5 || true
  mh_stop "$pid_latency" 5 || true
  mh_exec 3 curl -s --max-time 5 "http://127.0.0.1:$view_port/stats.json" \
    >"$out/$phase.view-stats.json" 2>/dev/null || true
  mh_stop "$pid_events" 5 || true
  mh_stop "$pid_view" 10 || echo "$?" >"$out/$phase.view.rc"
}

# ---- phase 1: steady ------------------------------------------------------------------------
steady_s=$((steady_min * 60))
if ((steady_s > 0)); then
  mh_node 3 steady.mvpd "$out/config/demo.yaml" "$out"
  pid_d=$MH_LAST_PID
  mh_status 3 "$out/config/demo.yaml" demo 180 --cameras cam0,cam1,cam2,cam3,cam4 >/dev/null ||
    { mh_log_tail "$out/steady.mvpd.log"; echo "soak: the demo daemon never streamed" >&2; exit 1; }
  attach steady 3 "$out/config/demo.yaml" "$steady_s"
  sampler steady "$out/steady.samples.tsv" "mvpd:$pid_d" "view:$pid_view" &
  pid_sampler=$!
  MH_PIDS+=("$pid_sampler")
  echo "soak: steady phase, mvpd pid $pid_d, until $(date -d "+${steady_s} sec" +%T)"
  end=$((SECONDS + steady_s))
  while ((SECONDS < end)); do
    mh_running "$pid_d" || { echo "soak: mvpd died in the steady phase" >&2; echo died >"$out/steady.died"; break; }
    sleep 5
  done
  detach steady
  kill "$pid_sampler" 2>/dev/null || true
  wait "$pid_sampler" 2>/dev/null || true
  t0=$(date +%s%N)
  mh_stop "$pid_d" 10 || echo "$?" >"$out/steady.mvpd.rc"
  echo "$(( ($(date +%s%N) - t0) / 1000000 ))" >"$out/steady.stop_ms"
fi

# ---- phase 2: a flapping camera and SIGHUP --------------------------------------------------
flap_s=$((flap_min * 60))
if ((flap_s > 0)); then
  mh_node 3 flap.inference "$split/inference.yaml" "$out"
  pid_i=$MH_LAST_PID
  mh_node 1 flap.capture-a "$split/capture-a.yaml" "$out"
  pid_a=$MH_LAST_PID
  mh_node 2 flap.capture-b.0 "$split/capture-b.yaml" "$out"
  pid_b=$MH_LAST_PID
  echo "$pid_b" >"$out/flap.capture-b.pid"
  mh_status 3 "$split/inference.yaml" multihost 180 --cameras cam0,cam1,cam2,cam3,cam4 \
    >/dev/null || { mh_log_tail "$out/flap.inference.log"; echo "soak: the split rig never streamed" >&2; exit 1; }
  attach flap 3 "$split/inference.yaml" "$flap_s"
  sampler flap "$out/flap.samples.tsv" "inference:$pid_i" "capture-a:$pid_a" "view:$pid_view" \
    "capture-b:$out/flap.capture-b.pid" &
  pid_sampler=$!
  MH_PIDS+=("$pid_sampler")
  echo "soak: flap phase, inference pid $pid_i, until $(date -d "+${flap_s} sec" +%T)"
  : >"$out/flap.events.tsv"
  start=$SECONDS
  next_hup=$((start + hup))
  next_unplug=$((start + period))
  next_plug=-1
  cycle=0
  while ((SECONDS < start + flap_s)); do
    mh_running "$pid_i" || { echo "soak: the inference node died" >&2; echo died >"$out/flap.died"; break; }
    mh_running "$pid_a" || { echo "soak: capture node a died" >&2; echo died >"$out/flap.died"; break; }
    if ((SECONDS >= next_unplug)); then
      printf 'unplug\t%s\n' "$(date +%s.%N)" >>"$out/flap.events.tsv"
      kill -KILL "$pid_b" 2>/dev/null || true
      wait "$pid_b" 2>/dev/null || true
      next_plug=$((next_unplug + period / 2))
      next_unplug=$((next_unplug + period))
    fi
    if ((next_plug >= 0 && SECONDS >= next_plug)); then
      cycle=$((cycle + 1))
      printf 'plug\t%s\n' "$(date +%s.%N)" >>"$out/flap.events.tsv"
      mh_node 2 "flap.capture-b.$cycle" "$split/capture-b.yaml" "$out"
      pid_b=$MH_LAST_PID
      echo "$pid_b" >"$out/flap.capture-b.pid"
      next_plug=-1
    fi
    if ((SECONDS >= next_hup)); then
      printf 'hup\t%s\n' "$(date +%s.%N)" >>"$out/flap.events.tsv"
      kill -HUP "$pid_i"
      next_hup=$((next_hup + hup))
    fi
    sleep 0.2
  done
  detach flap
  kill "$pid_sampler" 2>/dev/null || true
  wait "$pid_sampler" 2>/dev/null || true
  for p in "$pid_b" "$pid_a"; do mh_stop "$p" 10 || true; done
  t0=$(date +%s%N)
  mh_stop "$pid_i" 10 || echo "$?" >"$out/flap.inference.rc"
  echo "$(( ($(date +%s%N) - t0) / 1000000 ))" >"$out/flap.stop_ms"
fi

"$MH_PYTHON" "$here/lib/soak_report.py" report "$out" --recovery-goal-s 2
