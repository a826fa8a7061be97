#!/usr/bin/env bash
# One-command set-up on a fresh Debian 12 machine: installs every package mvpd needs (the list is
# scripts/packages.txt) and builds the project in Release into build/.
#
#   scripts/setup.sh            install packages (as root or through sudo) and build
#   MVPD_SKIP_APT=1 scripts/setup.sh   build only (MVPD_SKIP_NPM=1: no npm ci either)
#   CMAKE_PREFIX_PATH=/opt/libtorch scripts/setup.sh   build against a CUDA LibTorch
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

if [[ "${MVPD_SKIP_APT:-0}" != "1" ]]; then
  mapfile -t packages < <(grep -vE '^\s*(#|$)' scripts/packages.txt)
  missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
    sudo_cmd=()
    [[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
    export DEBIAN_FRONTEND=noninteractive
    "${sudo_cmd[@]}" apt-get update -qq
    "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
  else
    echo "setup: all ${#packages[@]} packages already installed"
  fi
fi

# The viewer's three.js and the browser test's playwright-core, exactly as viewer/package-lock.json
# pins them, from the npm registry: at set-up time only (the build copies three.js into the build
# tree; nothing is downloaded when building, testing or running). playwright-core never downloads
# a browser: the test drives Debian's chromium.
if [[ "${MVPD_SKIP_NPM:-0}" != "1" ]]; then
  npm ci --prefix viewer --no-audit --no-fund
fi

jobs="${MVPD_JOBS:-$(nproc)}"
cmake_args=(-S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release)
[[ -n "${CMAKE_PREFIX_PATH:-}" ]] && cmake_args+=("-DCMAKE_PREFIX_PATH=${CMAKE_PREFIX_PATH}")
cmake "${cmake_args[@]}"
cmake --build build -j "$jobs"
echo "setup: built into $here/build (binaries: build/mvpctl/mvpctl, build/service/mvpd)"
