#!/usr/bin/env bash
# The HTTP attacks of docs/reliability.md#http against the real programs: the demo daemon's
# /healthz (port 9464) and `mvpctl view`'s /scene.json (port 8080), each under 300 slow loris
# connections, 8 POSTs declaring 100 MB and a 10,000-connection flood, with 20 timed probes each
# (scripts/lib/http_attack.py). Not part of the test suite (http.HttpAttackTest.* is). Loopback
# only: it runs itself in a private network namespace (scripts/lib/private_netns.sh),
#
#   scripts/http-attack.sh          (build/ by default; MVPD_BUILD_DIR=... for another)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MVPD_BUILD_DIR:-$here/build}"
# shellcheck source=lib/private_netns.sh
source "$here/scripts/lib/private_netns.sh"
private_netns "$@"
log="$(mktemp -d)"
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$log"' EXIT
attack() {  # port path
  for mode in slowloris bodies flood; do /usr/bin/python3 "$here/scripts/lib/http_attack.py" "$1" "$mode" "$2"; done
}

"$build/service/mvpd" --config "$here/config/examples/demo.yaml" >"$log/mvpd" 2>&1 &
daemon=$!
for _ in $(seq 1 240); do
  [[ "$(curl -s -o /dev/null -w '%{http_code}' http://127.0.0.1:9464/healthz || true)" == 200 ]] && break
  sleep 0.5
done
echo "mvpd (demo) /healthz: $(curl -s -o /dev/null -w '%{http_code}' http://127.0.0.1:9464/healthz)"
attack 9464 /healthz
curl -s http://127.0.0.1:9464/metrics | grep '^mvpd_http_'
kill -TERM "$daemon" && wait "$daemon"

"$build/mvpctl/mvpctl" view --config "$here/config/examples/demo.yaml" --listen 127.0.0.1:8080 \
  >"$log/view" 2>&1 &
view=$!
for _ in $(seq 1 120); do
  [[ "$(curl -s -o /dev/null -w '%{http_code}' http://127.0.0.1:8080/scene.json || true)" == 200 ]] && break
  sleep 0.5
done
echo "mvpctl view /scene.json: $(curl -s -o /dev/null -w '%{http_code}' http://127.0.0.1:8080/scene.json)"
attack 8080 /scene.json
kill -INT "$view" && wait "$view"
