# shellcheck shell=bash
# Shared by the multihost tests (run by ctest inside scripts/test.sh's private network
# namespace, or from a root shell): the harness libraries, a scratch directory, teardown of the
# namespaces and the scratch directory on every way out. MH_BUILD_DIR comes from CMake.
set -euo pipefail
# With pipefail, `cmd | grep -q P` fails when grep -q exits at a match before cmd has written
# everything (cmd dies of SIGPIPE): the tests write `grep -q P <<<"$(cmd)"` instead.
source_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
# shellcheck source=../../scripts/lib/netns.sh
source "$source_dir/scripts/lib/netns.sh"
# shellcheck source=../../scripts/lib/multihost.sh
source "$source_dir/scripts/lib/multihost.sh"
# shellcheck disable=SC2034 # used by the tests that source this
examples="$source_dir/config/examples"
tmp="$(mktemp -d /tmp/mvpd-mhtest.XXXXXX)"
mh_test_cleanup() {
  mh_teardown
  if [[ "${MH_KEEP:-0}" == 1 ]]; then echo "kept $tmp" >&2; else rm -rf "$tmp"; fi
}
trap mh_test_cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# ctest's SKIP_RETURN_CODE for these tests.
MH_SKIP=77
if [[ $EUID -ne 0 ]]; then
  echo "SKIP: needs root for network namespaces" >&2
  exit $MH_SKIP
fi
mh_check_binaries
# Sanitizer trees run the daemons several times slower (the demo model's forward pass takes
# 2.2 s under TSan), so a test that needs some number of inferred frame sets asks for
# MH_SLOWDOWN times as many frames and waits that much longer (the tree's
# MVPD_TEST_TIMEOUT_SCALE, tests/CMakeLists.txt).
MH_SLOWDOWN="$(sed -n 's/^MVPD_TEST_TIMEOUT_SCALE:INTERNAL=//p' "$MH_BUILD_DIR/CMakeCache.txt" \
  2>/dev/null || true)"
MH_SLOWDOWN="${MH_SLOWDOWN:-1}"

fail() {
  local log
  echo "FAIL: $*" >&2
  for log in "$tmp"/*.log; do
    [[ -f "$log" ]] || continue
    echo "  $log:" >&2
    mh_log_tail "$log"
  done
  exit 1
}

# Starts echo --json on HOST into FILE (stderr to FILE.err); pid in MH_LAST_PID.
mh_echo_poses() {
  local host="$1" config="$2" count="$3" file="$4" timeout="${5:-180}"
  ip netns exec "$(mh_host_ns "$host")" "$MH_MVPCTL" echo --json --count "$count" \
    --timeout "$timeout" --config "$config" >"$file" 2>"$file.err" &
  MH_LAST_PID=$!
  MH_PIDS+=("$MH_LAST_PID")
}
