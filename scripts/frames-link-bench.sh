#!/usr/bin/env bash
# Measures one camera's frames link on this host (docs/multihost.md, "Shared memory"): a
# capture-role mvpd with one synthetic camera publishes its frames, `mvpctl frames-stats`
# receives them, both in a private network namespace (loopback only), optionally through
# Cyclone DDS's shared-memory transport (iceoryx: the RouDi daemon `iox-roudi`, Debian package
# `iceoryx`).
#
#   scripts/frames-link-bench.sh [--encoding jpeg|raw] [--shm] [--width W --height H --fps F]
#                                [--seconds S] [--build DIR]
#
# Prints frames-stats' report. Everything it starts is stopped on exit, also when interrupted.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
# shellcheck source=lib/private_netns.sh
source "$here/scripts/lib/private_netns.sh"
private_netns "$@"
encoding=jpeg shm=false width=1920 height=1080 fps=30 seconds=10 build="$here/build"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --encoding) encoding=$2; shift 2 ;;
    --shm) shm=true; shift ;;
    --width) width=$2; shift 2 ;;
    --height) height=$2; shift 2 ;;
    --fps) fps=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) echo "frames-link-bench: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ "$encoding" == jpeg || "$encoding" == raw ]] || { echo "frames-link-bench: --encoding jpeg|raw" >&2; exit 2; }
if $shm && ! command -v iox-roudi > /dev/null; then
  echo "frames-link-bench: --shm needs iox-roudi (apt-get install iceoryx)" >&2
  exit 2
fi
work=$(mktemp -d /tmp/frames-link.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2> /dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

cat > "$work/cyclonedds.xml" <<XML
<CycloneDDS><Domain id="any">
  <General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces></General>
  <SharedMemory><Enable>$shm</Enable></SharedMemory>
</Domain></CycloneDDS>
XML
cx=$((width / 2)) cy=$((height / 2)) f=$((width * 3 / 4))
cat > "$work/capture.yaml" <<YAML
rig: {name: linkbench}
cameras:
  - name: cam
    source: {type: synthetic, persons: 3, seed: 7, fps: $fps, width: $width, height: $height}
    calibration: {width: $width, height: $height, K: [[$f, 0, $cx], [0, $f, $cy], [0, 0, 1]],
                  R: [[1, 0, 0], [0, 0, -1], [0, 1, 0]], t: [0, 1500, 4000]}
service: {role: capture, frames: {encoding: $encoding}, http: {listen: ''}}
transport: {cyclonedds_xml: "file://$work/cyclonedds.xml"}
YAML
if $shm; then
  # RouDi's default pools stop at 4 MiB chunks, and a sample that fits no pool makes iceoryx
  # abort the publishing process: config/examples/multihost/roudi.toml holds 8 MiB chunks.
  iox-roudi -c "$here/config/examples/multihost/roudi.toml" > "$work/roudi.log" 2>&1 &
  pids+=($!)
  sleep 1
fi
"$build/service/mvpd" --config "$work/capture.yaml" > "$work/mvpd.log" 2>&1 &
pids+=($!)
echo "frames-link-bench: ${width}x${height} at $fps fps, $encoding, shared memory $shm"
CYCLONEDDS_URI="file://$work/cyclonedds.xml" "$build/mvpctl/mvpctl" frames-stats --rig linkbench \
  --camera cam --duration "$seconds" || { tail -5 "$work/mvpd.log" >&2; exit 1; }
