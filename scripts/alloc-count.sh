#!/usr/bin/env bash
# Heap allocations of the demo daemon in steady state, per frame set, by thread and by whose code
# asked for them (no allocation in the frame loop outside LibTorch's own). Runs mvpd on
# config/examples/demo.yaml (five synthetic cameras at --fps, default 10) in a private network
# namespace with build/service/libmvpd_alloc_count.so preloaded (service/bench/alloc_count.cpp),
# counts every malloc/calloc/realloc/memalign from --start seconds after start for --seconds,
# and divides by the frame sets the daemon published in that window (its health lines, once a
# second). Not a test: figures go to docs/performance.md.
#   scripts/alloc-count.sh [--fps N] [--precision fp32|bf16] [--start S] [--seconds S] [--build DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
# shellcheck source=lib/private_netns.sh
source "$here/scripts/lib/private_netns.sh"
private_netns "$@"
fps=10 precision=fp32 start=20 seconds=20 build="$here/build"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --fps) fps=$2; shift 2 ;;
    --precision) precision=$2; shift 2 ;;
    --start) start=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) echo "alloc-count: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
build=$(cd "$build" && pwd)
lib="$build/service/libmvpd_alloc_count.so"
[[ -f "$lib" ]] || { echo "alloc-count: $lib not built (MVPD_BUILD_BENCHMARKS=ON)" >&2; exit 1; }
examples="$here/config/examples"
rig=$(mktemp "$examples/.alloc-count-XXXXXX.yaml")  # beside demo.yaml: its relative paths hold
log=$(mktemp /tmp/alloc-count.XXXXXX.log)
out=$(mktemp /tmp/alloc-count.XXXXXX.tsv)
pid=
cleanup() {
  [[ -n "$pid" ]] && kill "$pid" 2> /dev/null && wait "$pid" 2> /dev/null || true
  rm -f "$rig" "$log" "$out"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
sed -e "s/fps: 10}/fps: $fps}/" -e "s/^  device: cpu$/  device: cpu\n  precision: $precision/" \
  -e "s/^  metrics_interval_s: .*/  metrics_interval_s: 1/" "$examples/demo.yaml" > "$rig"
: > "$out"
MVPD_ALLOC_START_S=$start MVPD_ALLOC_SECONDS=$seconds MVPD_ALLOC_OUT=$out LD_PRELOAD=$lib \
  "$build/service/mvpd" --config "$rig" > "$log" 2>&1 &
pid=$!
sleep "$(python3 -c "print($start + $seconds + 2)")"
kill "$pid" 2> /dev/null || true
wait "$pid" 2> /dev/null || true
pid=
grep -q window_start "$out" || { echo "alloc-count: no report (the daemon ended early?)" >&2; tail -5 "$log" >&2; exit 1; }
python3 - "$out" "$log" "$build/service/mvpd" "${MVPD_ALLOC_SITES:-12}" << 'PY'
import collections, datetime, re, subprocess, sys
rows = open(sys.argv[1]).read().splitlines()
t0, t1 = map(float, re.findall(r"[\d.]+", rows[0])[:2])
published = []  # (realtime s, frames published so far)
for line in open(sys.argv[2]):
    m = re.match(r"\[?(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d\.\d+)\]? .*health: .*\| published (\d+)", line)
    if m:
        t = datetime.datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S.%f").timestamp()
        published.append((t, int(m.group(2))))
def at(t):  # published count at the health line nearest to t
    return min(published, key=lambda p: abs(p[0] - t))[1]
sets = at(t1) - at(t0)
health = [l for l in open(sys.argv[2]) if "health:" in l]
print("# last health line:", health[-1].split("health:")[1].strip() if health else "none")
print(f"# window {t1 - t0:.0f} s, {sets} frame sets published in it")
by = collections.defaultdict(int)
sites = collections.defaultdict(int)
for r in rows[1:]:
    if r.startswith("site\t"):
        _, thread, obj, offset, n = r.split("\t")
        sites[(thread, offset)] += int(n)
        continue
    thread, obj, n = r.split("\t")
    group = re.sub(r"\d+$", "N", thread) if thread.startswith(("cap-cam", "http-io")) else thread
    by[(group, obj)] += int(n)
print(f"{'thread':16s} {'code':24s} {'allocations':>12s} {'per set':>10s} {'per s':>10s}")
for (thread, obj), n in sorted(by.items(), key=lambda kv: -kv[1]):
    print(f"{thread:16s} {obj:24s} {n:12d} {n / max(sets, 1):10.1f} {n / (t1 - t0):10.1f}")
# Where mvpd's own code allocates, for the inference worker: the first caller inside mvpd
# (function names only unless the build has debug information, e.g. RelWithDebInfo).
top = sorted(((n, off) for (t, off), n in sites.items() if t == "mvpd-infer"), reverse=True)
if top:
    print("# mvpd-infer: mvpd's own allocations by function (per set; addr2line)")
    # The return address points after the call: one byte back names the call itself.
    addrs = [hex(int(off, 16) - 1) for _, off in top]
    res = subprocess.run(["addr2line", "-f", "-C", "-e", sys.argv[3], *addrs],
                         capture_output=True, text=True).stdout.splitlines()
    by_func = collections.defaultdict(int)
    for k, (n, _) in enumerate(top):
        func = res[2 * k] if 2 * k < len(res) else "?"
        by_func[re.sub(r"\(.*", "", func)[:90]] += n
    for func, n in sorted(by_func.items(), key=lambda kv: -kv[1])[: int(sys.argv[4])]:
        print(f"{n / max(sets, 1):8.1f}  {func}")
PY
