#!/usr/bin/env bash
# Python consumer benchmark: `mvpctl pub --synthetic` at 100 frames/s of 20 persons, received at
# once by `mvpctl stats` (the C++ client) and by python/bench/subscriber_bench.py (mvpd.Subscriber,
# iteration and callback form, one run each). The Python figure "added" is, per frame, the time
# from the C++ client taking the frame from DDS to the Python code holding it; "transit" is
# publish -> Python, to set beside stats' publish -> receipt of the same frames. Runs itself in a
# private network namespace. Not a test: figures go to docs/performance.md with the machine.
#
#   python/bench/bench_python.sh [build-dir] [frames]     (defaults: build, 3000 = 30 s a run)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$(cd "${1:-$here/build}" && pwd)"
frames="${2:-3000}"
mvpctl="$build/mvpctl/mvpctl"
python="${MVPD_PYTHON:-/usr/bin/python3}"
[[ -x "$mvpctl" ]] || { echo "bench_python: $mvpctl not built" >&2; exit 1; }
[[ -f "$build/python/mvpd/__init__.py" ]] || { echo "bench_python: mvpd_python not built" >&2; exit 1; }
# shellcheck source=../../scripts/lib/private_netns.sh
source "$here/scripts/lib/private_netns.sh"
private_netns "$@"
export PYTHONPATH="$build/python"
tmp="$(mktemp -d)"
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$tmp"' EXIT

echo "# $(date -u +%FT%TZ) $(uname -r) $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
for mode in iterate callback; do
  topic="bench/python_$mode"
  # --duration bounds the run when best effort loses some of the frames (a loaded machine).
  "$mvpctl" stats --loopback --topic "$topic" --count "$frames" --timeout 60 \
      --duration $((frames / 100 + 15)) --json > "$tmp/stats.json" &
  stats=$!
  "$python" "$here/python/bench/subscriber_bench.py" --loopback --topic "$topic" \
      --count "$frames" --mode "$mode" > "$tmp/py.json" &
  py=$!
  # Both readers discovered before the first frame: stats + the Python subscriber.
  "$mvpctl" pub --loopback --topic "$topic" --synthetic --persons 20 --rate 100 \
      --count "$frames" --wait-subscribers 2 --quiet
  wait "$stats" "$py"
  echo "mvpctl stats ($mode run): $(cat "$tmp/stats.json")"
  echo "python $mode: $(grep -v '^ready' "$tmp/py.json")"
done
