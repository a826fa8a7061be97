#!/usr/bin/env bash
# The namespace harness itself (scripts/lib/netns.sh), with the existing pose tools: `mvpctl pub
# --synthetic` on host 1 reaches `mvpctl echo` on host 2 through the bridge namespace, with
# Cyclone's multicast discovery on the veth links and the examples' Cyclone XML (interface mh0).
# Catches: hosts that cannot see each other (no multicast route, bridge snooping, wrong interface
# in the XML), a harness that leaks into the caller's namespace (an interface or address there),
# and a teardown that leaves namespaces or processes behind, also when the script is killed.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
xml="$examples/multihost/cyclonedds.xml"
links_before="$(ip -o link show | wc -l)"
mh_setup 2
[[ "$(ip -o link show | wc -l)" == "$links_before" ]] || fail "mh_setup added an interface to the caller's namespace"
grep -q "$MH_SUBNET" <<<"$(ip -o addr show)" && fail "a harness address appeared in the caller's namespace"
grep -q "$(mh_host_addr 1)/24" <<<"$(mh_exec 1 ip -o addr show dev mh0)" || fail "host 1 has no address"

mh_spawn 1 "$tmp/pub.log" "$MH_MVPCTL" pub --synthetic --rate 20 --domain 7 --cyclonedds-xml "$xml"
pub=$MH_LAST_PID
mh_exec 2 "$MH_MVPCTL" echo --json --count 5 --timeout 30 --domain 7 --cyclonedds-xml "$xml" \
  >"$tmp/echo.jsonl" 2>"$tmp/echo.log" || fail "echo on host 2 received no frames from host 1"
[[ "$(grep -c '"rig": "synthetic"' "$tmp/echo.jsonl")" == 5 ]] || fail "echo printed $(wc -l <"$tmp/echo.jsonl") lines, expected 5 frames"
mh_stop "$pub" 5 || true

# Teardown on SIGTERM: a child script sets up its own hosts, is killed, leaves nothing.
child_id="${MH_ID}c"
MH_ID="$child_id" bash -c 'source "$1/scripts/lib/netns.sh"; mh_install_traps; mh_setup 2
  mh_spawn 1 /dev/null sleep 300; echo "up $MH_LAST_PID"; wait' _ "$source_dir" >"$tmp/child.out" 2>&1 &
child=$!
for _ in $(seq 100); do grep -q up "$tmp/child.out" && break; sleep 0.1; done
grep -q "^${child_id}-h1" <<<"$(ip netns list)" || fail "the child made no namespaces: $(cat "$tmp/child.out")"
kill -TERM "$child"
wait "$child" || true
grep -q "^${child_id}-" <<<"$(ip netns list)" && fail "namespaces left after SIGTERM: $(ip netns list | grep "^${child_id}-")"
sleeper="$(awk '/^up /{print $2}' "$tmp/child.out")"
kill -0 "$sleeper" 2>/dev/null && fail "process $sleeper of the killed script's namespaces survived"
mh_teardown
grep -q "^${MH_ID}-" <<<"$(ip netns list)" && fail "mh_teardown left namespaces"
echo "PASS: pub on $(mh_host_addr 1) reached echo on $(mh_host_addr 2); teardown complete"
