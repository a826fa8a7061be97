#!/usr/bin/env bash
# Builds (if needed) and runs the whole test suite through ctest inside a private network
# namespace: a fresh netns with only loopback up (multicast on, for DDS discovery), so no test can
# put a packet on a real network. Extra arguments go to ctest (e.g. -R capture).
#
#   scripts/test.sh                 build/ (Release)
#   MVPD_BUILD_DIR=build-asan scripts/test.sh   another build tree (e.g. a sanitizer preset)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
build="${MVPD_BUILD_DIR:-build}"
jobs="${MVPD_JOBS:-$(nproc)}"

if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" -j "$jobs"

# shellcheck source=lib/private_netns.sh
source "$here/scripts/lib/private_netns.sh"
private_netns "$@"
# The asan preset: system libraries' deliberate exit-time memory is suppressed by name
# (tests/lsan.supp, each entry with its reason); everything else LeakSanitizer finds fails.
if grep -q '^MVPD_SANITIZE:STRING=address$' "$build/CMakeCache.txt"; then
  export LSAN_OPTIONS="suppressions=$here/tests/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
fi
# The tsan preset: the Debian libraries' own synchronisation, invisible to TSan, is suppressed by
# library (tests/tsan.supp, each entry with its reason); every other report fails its test.
# ignore_noninstrumented_modules: memcpy and the other interceptors, when an uninstrumented library
# (OpenCV's TBB workers, LibTorch's OpenMP team) calls them, hand over memory through that
# library's own invisible synchronisation. Checking those calls gives only reports that have to be
# suppressed, and TSan's suppressed-report path is linear in the reports so far: the calibration
# solve went from 45 s to over 10 minutes. Our code's own accesses are still all checked.
if grep -q '^MVPD_SANITIZE:STRING=thread$' "$build/CMakeCache.txt"; then
  export TSAN_OPTIONS="suppressions=$here/tests/tsan.supp:ignore_noninstrumented_modules=1${TSAN_OPTIONS:+:$TSAN_OPTIONS}"
fi
# The default limit for a test that states none, scaled as tests/CMakeLists.txt scales the stated
# ones (mvpd_timeout, MVPD_TEST_TIMEOUT_SCALE: 4 in a sanitizer tree).
scale="$(sed -n 's/^MVPD_TEST_TIMEOUT_SCALE:INTERNAL=//p' "$build/CMakeCache.txt")"
timeout=$((600 * ${scale:-1}))
cd "$build"
# No retries: a test that fails once is a bug to find (tests sharing a resource, such as the fake
# GigE camera's port, declare a RESOURCE_LOCK instead).
ctest --output-on-failure -j "$jobs" --timeout "$timeout" "$@"
