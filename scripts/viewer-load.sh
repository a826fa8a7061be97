#!/usr/bin/env bash
# The web viewer under load: `mvpctl pub --synthetic` at 30 frames/s of 20 persons into
# `mvpctl view`, the page open in headless chromium for a couple of minutes; prints the page's
# frame rate, the browser's JS heap and the server's RSS at start and end (docs/performance.md).
# Runs in a private network namespace (loopback only), like scripts/test.sh.
#
#   scripts/viewer-load.sh                       120 s, 30 frames/s, 20 persons
#   DURATION=300 RATE=30 PERSONS=20 scripts/viewer-load.sh
#   MVPD_BUILD_DIR=build-asan scripts/viewer-load.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MVPD_BUILD_DIR:-build}"
[[ "$build" = /* ]] || build="$here/$build"
# shellcheck source=lib/private_netns.sh
source "$here/scripts/lib/private_netns.sh"
private_netns "$@"
export MVPCTL_PATH="$build/mvpctl/mvpctl" MVPD_SOURCE_DIR="$here"
exec node "$here/tests/viewer/load.mjs"
