# shellcheck shell=bash
# Hosts on one machine: network namespaces joined by veth pairs through a bridge namespace, for
# the multi-host demo and tests (docs/multihost.md). Source it; needs root (or CAP_NET_ADMIN and
# CAP_SYS_ADMIN) and iproute2.
#
#        host 1 (mh0 10.218.0.11/24)     host 2 (mh0 10.218.0.12/24)     ...
#                 |  veth                          |  veth
#        bridge namespace:  vh1 ---- br0 ---- vh2 ---- ...   (a Linux bridge, snooping off)
#
# Every name is unique per run (MH_ID, default mvpdnet<pid>): namespaces ${MH_ID}-br and
# ${MH_ID}-h1..hN, so parallel runs never collide. The interfaces and addresses exist only inside
# those namespaces: the caller's namespace (the root one or scripts/test.sh's private one) gets
# nothing but the /run/netns entries `ip netns add` makes, and those are removed by mh_teardown.
# Each host has loopback up (multicast on) and a multicast route on mh0, so Cyclone DDS's default
# SPDP multicast discovery (239.255.0.1) runs over the links; every host uses the same Cyclone XML
# naming interface mh0 (config/examples/multihost/cyclonedds.xml).
#
#   source scripts/lib/netns.sh
#   mh_install_traps              # teardown on EXIT, INT, TERM (also when a command fails)
#   mh_setup 3                    # bridge + hosts 1..3
#   mh_spawn 1 /tmp/a.log mvpd --config capture-a.yaml     # background; pid in MH_LAST_PID
#   mh_exec 3 mvpctl echo --json --count 5                 # foreground
#   mh_netem 3 delay 20ms loss 1%  /  mh_shape 3 rate 4mbit burst 64kb latency 50ms  # link faults
#   mh_teardown                   # also called by the traps; idempotent
#
# Functions return non-zero with a message on stderr ("netns: ...") when a step fails.

MH_ID="${MH_ID:-mvpdnet$$}"
MH_SUBNET="${MH_SUBNET:-10.218.0}"  # /24; host i is ${MH_SUBNET}.$((10 + i))
MH_IFACE=mh0                        # the host side of each veth, inside the host namespace
# shellcheck disable=SC2034 # read by callers: the number of hosts made
MH_HOSTS=0
MH_PIDS=()
MH_LAST_PID=
MH_TORN_DOWN=0

mh_err() { echo "netns: $*" >&2; }

mh_bridge_ns() { echo "${MH_ID}-br"; }
mh_host_ns() { echo "${MH_ID}-h$1"; }
mh_host_addr() { echo "${MH_SUBNET}.$((10 + $1))"; }
# The bridge-side end of host i's veth (inside the bridge namespace): where link faults go.
mh_bridge_port() { echo "vh$1"; }

# Creates the bridge namespace and hosts 1..N. Fails (and leaves teardown to mh_teardown) when a
# namespace or link cannot be made, e.g. without root.
mh_setup() {
  local n="$1" i br host
  if [[ -z "$n" || "$n" -lt 1 || "$n" -gt 200 ]]; then
    mh_err "mh_setup: host count '$n' is not in 1..200"
    return 2
  fi
  if ! command -v ip >/dev/null; then
    mh_err "ip (iproute2) is not installed"
    return 1
  fi
  br="$(mh_bridge_ns)"
  ip netns add "$br" || { mh_err "cannot create namespace $br (needs root)"; return 1; }
  MH_HOSTS=0
  ip -n "$br" link set lo up || return 1
  ip -n "$br" link add br0 type bridge || { mh_err "cannot create a bridge in $br"; return 1; }
  # Without a multicast querier the bridge's IGMP snooping may stop forwarding the discovery
  # group after its membership timer; flooding multicast to every port is what a small switch does.
  ip -n "$br" link set br0 type bridge mcast_snooping 0 || return 1
  ip -n "$br" link set br0 up || return 1
  for ((i = 1; i <= n; i++)); do
    host="$(mh_host_ns "$i")"
    ip netns add "$host" || { mh_err "cannot create namespace $host"; return 1; }
    MH_HOSTS=$i
    # Created inside the bridge namespace, one end moved straight into the host: no interface
    # ever appears in the caller's namespace.
    ip -n "$br" link add "$(mh_bridge_port "$i")" type veth peer name "$MH_IFACE" netns "$host" ||
      { mh_err "cannot create the veth pair for host $i"; return 1; }
    ip -n "$br" link set "$(mh_bridge_port "$i")" master br0 up || return 1
    ip -n "$host" link set lo up || return 1
    ip -n "$host" link set lo multicast on || return 1
    ip -n "$host" addr add "$(mh_host_addr "$i")/24" dev "$MH_IFACE" || return 1
    ip -n "$host" link set "$MH_IFACE" multicast on up || return 1
    ip -n "$host" route add 224.0.0.0/4 dev "$MH_IFACE" || return 1
  done
}

# Runs a command in host i's namespace, in the foreground; returns its exit status.
mh_exec() {
  local i="$1"
  shift
  ip netns exec "$(mh_host_ns "$i")" "$@"
}

# Starts a command in host i's namespace in the background with stdout and stderr to LOG.
# MH_LAST_PID is its pid (`ip netns exec` execs the command, so this is the command itself);
# mh_teardown stops it.
mh_spawn() {
  local i="$1" log="$2"
  shift 2
  ip netns exec "$(mh_host_ns "$i")" "$@" >"$log" 2>&1 &
  MH_LAST_PID=$!
  MH_PIDS+=("$MH_LAST_PID")
}

# Stops one process started by mh_spawn: SIGTERM, then SIGKILL after GRACE seconds (default 10).
# Returns its exit status (143 when SIGTERM ended it without a handler).
mh_stop() {
  local pid="$1" grace="${2:-10}" t
  local rc=0
  if kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null || true
  fi
  for ((t = 0; t < grace * 10; t++)); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$pid" 2>/dev/null; then
    mh_err "pid $pid ignored SIGTERM for ${grace} s: killing it"
    kill -KILL "$pid" 2>/dev/null || true
  fi
  wait "$pid" 2>/dev/null || rc=$?
  return $rc
}

# True while a process started by mh_spawn runs.
mh_running() { kill -0 "$1" 2>/dev/null; }

# Removes everything mh_setup made: stops the processes mh_spawn started (SIGTERM, then SIGKILL),
# kills any process still inside one of this run's namespaces (only ours: they are named by
# MH_ID), deletes the namespaces (their veths and the bridge go with them). Idempotent.
mh_teardown() {
  local pid i ns
  [[ "$MH_TORN_DOWN" == 1 ]] && return 0
  MH_TORN_DOWN=1
  # Callers run under `set -e`: every step here may fail (a process already gone) and must not
  # end the teardown early.
  for pid in "${MH_PIDS[@]}"; do
    kill -TERM "$pid" 2>/dev/null || true
  done
  for pid in "${MH_PIDS[@]}"; do
    for ((i = 0; i < 50; i++)); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  for ns in $(ip netns list 2>/dev/null | awk '{print $1}' |
    grep -E "^${MH_ID}-(br|probe|h[0-9]+)\$" || true); do
    for pid in $(ip netns pids "$ns" 2>/dev/null || true); do
      kill -KILL "$pid" 2>/dev/null || true
    done
    ip netns del "$ns" 2>/dev/null || mh_err "could not delete namespace $ns"
  done
  MH_PIDS=()
  return 0
}

# Teardown on every way out: normal exit, a failing command under `set -e`, SIGINT, SIGTERM.
# The signal traps exit with 128+signal so the EXIT trap runs the teardown once.
mh_install_traps() {
  trap 'mh_teardown' EXIT
  trap 'mh_err "interrupted: tearing down"; exit 130' INT
  trap 'mh_err "terminated: tearing down"; exit 143' TERM
}

# Applies `tc qdisc ... netem ARGS` on host i's link (the bridge-side port, so it shapes what
# the bridge sends to host i). Returns 3 with a message when the kernel has no sch_netem
# ("Specified qdisc kind is unknown"), other non-zero on other failures.
mh_netem() {
  local i="$1" out
  shift
  if ! command -v tc >/dev/null; then
    mh_err "tc (iproute2) is not installed"
    return 1
  fi
  if ! out="$(ip netns exec "$(mh_bridge_ns)" tc qdisc replace dev "$(mh_bridge_port "$i")" root netem "$@" 2>&1)"; then
    if grep -q "qdisc kind is unknown" <<<"$out"; then
      mh_err "this kernel has no netem qdisc (sch_netem): $out"
      return 3
    fi
    mh_err "tc netem on host $i's link failed: $out"
    return 1
  fi
}

# Limits host i's link (the bridge-side port: what the bridge sends to host i) with a token
# bucket: `mh_shape i rate 4mbit burst 64kb latency 50ms` (tc-tbf arguments); packets beyond the
# bucket and its queue are dropped. tbf is in kernels that lack netem. `mh_shape i off` removes it.
mh_shape() {
  local i="$1" out
  shift
  if [[ "${1:-}" == off ]]; then
    ip netns exec "$(mh_bridge_ns)" tc qdisc del dev "$(mh_bridge_port "$i")" root 2>/dev/null || true
    return 0
  fi
  if ! out="$(ip netns exec "$(mh_bridge_ns)" tc qdisc replace dev "$(mh_bridge_port "$i")" root tbf "$@" 2>&1)"; then
    mh_err "tc tbf on host $i's link failed: $out"
    return 1
  fi
}

# True (0) when netem can be applied here: probes on a scratch veth pair in a throwaway
# namespace, so nothing else is touched. Prints the kernel's answer on failure.
mh_netem_available() {
  local probe="${MH_ID}-probe" out rc=0
  ip netns add "$probe" || return 1
  ip -n "$probe" link add d0 type veth peer name d1 && ip -n "$probe" link set d0 up || rc=1
  if [[ $rc == 0 ]]; then
    out="$(ip netns exec "$probe" tc qdisc add dev d0 root netem delay 1ms 2>&1)" || {
      echo "$out" >&2
      rc=1
    }
  fi
  ip netns del "$probe"
  return $rc
}
