# shellcheck shell=bash
# One script in a private network namespace: a fresh netns with only loopback up (multicast on,
# for DDS discovery), so nothing the script starts can put a packet on a real network. Source it
# and call it with the script's arguments before anything that needs the network:
#
#   source "$here/scripts/lib/private_netns.sh"
#   private_netns "$@"
#
# Outside the namespace it re-executes the script ("$0" with the same arguments) under
# `unshare -n` with MVPD_IN_NETNS=1, so it does not return; it exits 1 with a message when no
# namespace can be made (needs root or user namespaces). Inside (MVPD_IN_NETNS=1) it brings
# loopback up with multicast on and returns; it exits 1, touching nothing, when any interface
# but loopback exists (fail closed). Needs iproute2 and util-linux's unshare.

private_netns() {
  local name
  name="$(basename "$0")"
  if [[ "${MVPD_IN_NETNS:-0}" != "1" ]]; then
    if ! unshare -n true 2>/dev/null; then
      echo "$name: cannot create a private network namespace (needs root or user namespaces);" \
        "refusing to run what could reach a real network" >&2
      exit 1
    fi
    exec unshare -n env MVPD_IN_NETNS=1 "$0" "$@"
  fi
  # Checked before loopback is touched. No `cmd | grep -q` under pipefail: grep -q exits at its
  # first match, cmd may then die of SIGPIPE, and the pipeline's status is that failure, so a
  # match would read as none.
  # shellcheck disable=SC2143
  if [[ -n "$(ip -o link show | grep -v ': lo:')" ]]; then
    echo "$name: unexpected network interfaces in the private namespace" >&2
    ip -o link show >&2
    exit 1
  fi
  ip link set lo up
  ip link set lo multicast on
}
