#!/usr/bin/env bash
# The GPU path in one command: builds the inference-only configuration (-DMVPD_INFERENCE_ONLY=ON:
# LibTorch alone) against this machine's LibTorch, checks CUDA fp32 against CPU fp32 on the
# r18-3view fixture (<= 0.05 mm on every decoder layer, the same persons), reports CUDA fp16
# against fp32, and benchmarks the released architecture (ResNet-50, 960x512, 6 layers) at 5 views
# in fp32, tf32 and fp16, with and without CUDA graphs. All figures end up in one file,
# OUT/device-check.json, with a readable OUT/device-check.md beside it.
#
#   scripts/device-check.sh prepare [--full-build build] [--fixture DIR] [--inputs out/device-inputs]
#       On the development machine (full build, ../shared fixtures): writes the inputs a GPU
#       machine needs into one ignored folder (~41 MiB; the device tool carries up to 64 MiB).
#   scripts/device-check.sh [run] [--inputs out/device-inputs] [--out out/device-check]
#                           [--build-dir out/build-infer] [--fixture DIR] [--iterations 30]
#                           [--threads N] [--cpu-bench] [--torch-prefix DIR]
#       On any machine with a LibTorch: PyTorch's (python3 -c 'import torch;
#       print(torch.utils.cmake_prefix_path)') when python3 has torch, otherwise the system's
#       (Debian's libtorch-dev). Without CUDA it runs the CPU parts and says CUDA is absent.
#       --fixture (default ../shared/fixtures/mvp/r18-3view when present) adds the CPU check
#       against the fixture's expected outputs with its original fp32 weights.
#
# Finishes within 8 minutes: every step runs under a timeout cut to the time left, and a step
# that does not fit is recorded as skipped. Exit status: 0 when every step ran and every parity
# check passed, 1 otherwise, 2 for bad arguments.
set -uo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
die() { echo "device-check: $*" >&2; exit 2; }

mode=run
case "${1:-}" in
  prepare) mode=prepare; shift ;;
  run) shift ;;
esac

inputs=out/device-inputs
out=out/device-check
build=out/build-infer
full_build=build
fixture=""
iterations=30
threads=""
cpu_bench=0
torch_prefix=""
budget_s=${MVPD_DEVICE_CHECK_BUDGET_S:-480}
while [ $# -gt 0 ]; do
  case "$1" in
    --inputs) inputs=${2:?}; shift 2 ;;
    --out) out=${2:?}; shift 2 ;;
    --build-dir) build=${2:?}; shift 2 ;;
    --full-build) full_build=${2:?}; shift 2 ;;
    --fixture) fixture=${2:?}; shift 2 ;;
    --iterations) iterations=${2:?}; shift 2 ;;
    --threads) threads=${2:?}; shift 2 ;;
    --cpu-bench) cpu_bench=1; shift ;;
    --torch-prefix) torch_prefix=${2:?}; shift 2 ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
[[ "$iterations" =~ ^[1-9][0-9]*$ ]] || die "--iterations must be a positive integer, not '$iterations'"
[ -z "$threads" ] || [[ "$threads" =~ ^[1-9][0-9]*$ ]] || die "--threads must be a positive integer"
cd "$repo" || exit 1
[ -n "$fixture" ] || { [ -f ../shared/fixtures/mvp/r18-3view/expected.pt ] && fixture=../shared/fixtures/mvp/r18-3view; }
thread_args=()
[ -z "$threads" ] || thread_args=(--threads "$threads")

if [ "$mode" = prepare ]; then
  tool="$full_build/inference/standalone/mvpd-infer-check"
  [ -x "$tool" ] || die "$tool not found: build it first (ninja -C $full_build mvpd-infer-check)"
  [ -n "$fixture" ] && [ -f "$fixture/model.pth.tar" ] ||
    die "the r18-3view fixture is not at ../shared/fixtures/mvp/r18-3view: pass --fixture DIR"
  exec "$tool" prepare --fixture "$fixture" \
    --released-config tests/inference/data/best_model_config.yaml --out "$inputs" "${thread_args[@]}"
fi

mkdir -p "$out/logs" || exit 1
rm -f "$out"/*.json "$out/steps.tsv" "$out/device-check.md"
start=$(date +%s)
printf 'step\tstatus\tseconds\tlog\n' > "$out/steps.tsv"

# step NAME TIMEOUT_S CMD...: runs CMD with its output in logs/NAME.log under a timeout cut to
# the budget left; records ok / failed (rc) / timeout / skipped in steps.tsv.
step() {
  local name=$1 limit=$2; shift 2
  local left=$((budget_s - ($(date +%s) - start)))
  [ "$limit" -le "$left" ] || limit=$left
  if [ "$limit" -lt 20 ]; then
    printf '%s\tskipped (time budget spent)\t0\t\n' "$name" >> "$out/steps.tsv"
    echo "== $name: skipped, the ${budget_s} s budget is spent"
    return 1
  fi
  echo "== $name (timeout ${limit} s)"
  local t0 rc status
  t0=$(date +%s)
  timeout --kill-after=10 "$limit" "$@" > "$out/logs/$name.log" 2>&1
  rc=$?
  case $rc in
    0) status=ok ;;
    124|137) status="timeout after ${limit} s" ;;
    *) status="failed (exit $rc)" ;;
  esac
  printf '%s\t%s\t%s\tlogs/%s.log\n' "$name" "$status" $(($(date +%s) - t0)) "$name" >> "$out/steps.tsv"
  tail -n 25 "$out/logs/$name.log"
  echo "-- $name: $status"
  return $rc
}

# LibTorch: an explicit prefix, else PyTorch's, else whatever CMake finds (Debian's).
if [ -z "$torch_prefix" ] && command -v python3 > /dev/null &&
   python3 -c 'import torch' > /dev/null 2>&1; then
  torch_prefix=$(python3 -c 'import torch; print(torch.utils.cmake_prefix_path)')
fi
# CUDA: nvcc for CMake's CUDA detection inside TorchConfig; the GPU's own architecture so that
# nothing has to probe for it.
if ! command -v nvcc > /dev/null && [ -x /usr/local/cuda/bin/nvcc ]; then
  export PATH=/usr/local/cuda/bin:$PATH
fi
if command -v nvcc > /dev/null; then
  export CUDACXX=${CUDACXX:-$(command -v nvcc)}
  if [ -z "${TORCH_CUDA_ARCH_LIST:-}" ] && command -v nvidia-smi > /dev/null; then
    cap=$(nvidia-smi --query-gpu=compute_cap --format=csv,noheader 2> /dev/null | head -n 1 | tr -d ' ')
    [ -z "$cap" ] || export TORCH_CUDA_ARCH_LIST=$cap
  fi
fi
{
  echo "date $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "host_cpu $(grep -m1 'model name' /proc/cpuinfo 2> /dev/null | cut -d: -f2- | sed 's/^ //')"
  echo "host_cores $(nproc)"
  echo "torch_prefix ${torch_prefix:-(system)}"
  echo "nvcc $(command -v nvcc || echo none)"
  command -v nvidia-smi > /dev/null &&
    nvidia-smi --query-gpu=name,driver_version,memory.total,compute_cap --format=csv,noheader 2>&1 |
    sed 's/^/gpu /'
  git -C "$repo" rev-parse --short HEAD 2> /dev/null | sed 's/^/commit /'
} > "$out/machine.txt"

generator="Unix Makefiles"
command -v ninja > /dev/null && generator=Ninja
cmake_args=(-S "$repo" -B "$build" -G "$generator" -DCMAKE_BUILD_TYPE=Release -DMVPD_INFERENCE_ONLY=ON)
[ -z "$torch_prefix" ] || cmake_args+=("-DCMAKE_PREFIX_PATH=$torch_prefix")
# A build folder configured with another generator cannot be reused.
if [ -f "$build/CMakeCache.txt" ] && ! grep -q "^CMAKE_GENERATOR:INTERNAL=$generator\$" "$build/CMakeCache.txt"; then
  rm -rf "$build"
fi
ok=1
step configure 150 cmake "${cmake_args[@]}" || ok=0
[ $ok = 1 ] && { step build "${MVPD_DEVICE_CHECK_BUILD_TIMEOUT_S:-300}" cmake --build "$build" --target mvpd-infer-check -j "$(nproc)" || ok=0; }
tool="$build/inference/standalone/mvpd-infer-check"
cuda=0
if [ $ok = 1 ]; then
  step info 30 "$tool" info || ok=0
  grep -q '^cuda_available 1' "$out/logs/info.log" && cuda=1
fi

ran_parity=0
if [ $ok = 1 ] && [ -n "$fixture" ] && [ -f "$inputs/r18-3view.model" ]; then
  # The fixture's original fp32 weights: the CPU against the authors' outputs, CUDA against CPU.
  mkdir -p "$out/poses/fixture"
  step parity-fixture 150 "$tool" parity --model "$inputs/r18-3view.model" \
    --weights "$fixture/model.pth.tar" --inputs "$fixture/inputs.pt" \
    --expected "$fixture/expected.pt" --devices cpu,cuda --poses-dir "$out/poses/fixture" \
    --json "$out/parity-fixture.json" "${thread_args[@]}" || ok=0
  ran_parity=1
fi
if [ $ok = 1 ] && [ -f "$inputs/r18-3view-fp16.pth" ]; then
  # The carried fp16-stored weights: this CPU against the CPU of the machine that prepared them
  # (another LibTorch), CUDA against this CPU.
  mkdir -p "$out/poses/carried"
  step parity-carried 150 "$tool" parity --model "$inputs/r18-3view.model" \
    --weights "$inputs/r18-3view-fp16.pth" --inputs "$inputs/inputs.pt" \
    --reference "$inputs/reference-cpu.pt" --devices cpu,cuda --poses-dir "$out/poses/carried" \
    --json "$out/parity-carried.json" "${thread_args[@]}" || ok=0
  ran_parity=1
fi
if [ $ran_parity = 0 ] && [ $ok = 1 ]; then
  echo "device-check: no parity inputs in $inputs: run 'scripts/device-check.sh prepare' where the full build and ../shared are" >&2
  printf 'parity\tfailed (no inputs in %s)\t0\t\n' "$inputs" >> "$out/steps.tsv"
  ok=0
fi

if [ -f "$tool" ] && [ -f "$inputs/released.model" ]; then
  if [ $cuda = 1 ]; then
    # Eager runs first: a failed graph capture can only spoil its own process.
    for p in fp32 tf32 fp16; do
      step "bench-$p" 120 "$tool" bench --model "$inputs/released.model" --views 5 --device cuda \
        --precision $p --iterations "$iterations" --json "$out/bench-$p.json" || ok=0
    done
    for p in fp16 fp32; do
      step "bench-$p-graphs" 120 "$tool" bench --model "$inputs/released.model" --views 5 \
        --device cuda --precision $p --graphs --iterations "$iterations" \
        --json "$out/bench-$p-graphs.json" || ok=0
    done
  fi
  if [ $cpu_bench = 1 ]; then
    step bench-cpu-fp32 300 "$tool" bench --model "$inputs/released.model" --views 5 --device cpu \
      --precision fp32 --iterations 2 --warmup 1 --json "$out/bench-cpu-fp32.json" \
      "${thread_args[@]}" || ok=0
  fi
fi

# One file with every figure, and a readable summary of it.
python3 - "$out" "$ok" "$cuda" "$(($(date +%s) - start))" <<'PY'
import json, os, sys
out, ok, cuda, seconds = sys.argv[1], sys.argv[2] == "1", sys.argv[3] == "1", int(sys.argv[4])
def load(name):
    p = os.path.join(out, name)
    return json.load(open(p)) if os.path.exists(p) else None
machine = {}
for line in open(os.path.join(out, "machine.txt")):
    k, _, v = line.rstrip("\n").partition(" ")
    machine.setdefault(k, v) if k != "gpu" else machine.setdefault("gpus", []).append(v)
info = {}
if os.path.exists(os.path.join(out, "logs/info.log")):
    for line in open(os.path.join(out, "logs/info.log")):
        k, _, v = line.rstrip("\n").partition(" ")
        info[k] = v
steps = [dict(zip(["step", "status", "seconds", "log"], l.rstrip("\n").split("\t")))
         for l in list(open(os.path.join(out, "steps.tsv")))[1:]]
parity = {k: load(f"parity-{k}.json") for k in ("fixture", "carried")}
bench = [b for b in (load(f"bench-{n}.json") for n in
         ("fp32", "tf32", "fp16", "fp16-graphs", "fp32-graphs", "cpu-fp32")) if b]
checks_pass = all(p["pass"] for p in parity.values() if p)
report = {
    "tool": "scripts/device-check.sh", "machine": machine, "build": info,
    "cuda": {"available": cuda, "absent_because": info.get("cuda_absent", "")},
    "steps": steps, "parity": parity, "bench": bench, "seconds": seconds,
    "pass": ok and checks_pass and all(s["status"] == "ok" for s in steps),
}
json.dump(report, open(os.path.join(out, "device-check.json"), "w"), indent=1)

md = ["# device-check", ""]
md.append(f"- machine: {machine.get('host_cpu', '?')}, {machine.get('host_cores', '?')} cores; "
          f"GPU: {'; '.join(machine.get('gpus', [])) or 'none'}")
md.append(f"- LibTorch {info.get('torch', '?')} ({machine.get('torch_prefix')}), commit {machine.get('commit', '?')}, {machine.get('date', '')}")
md.append("- CUDA: " + ("available, " + info.get("cuda_device", "") if cuda else
                         "**absent** (" + info.get("cuda_absent", "build did not run") + "): CPU parts only"))
md.append(f"- result: **{'PASS' if report['pass'] else 'FAIL'}** in {seconds} s")
md += ["", "| step | status | s |", "|---|---|---:|"]
md += [f"| {s['step']} | {s['status']} | {s['seconds']} |" for s in steps]
for name, p in parity.items():
    if not p:
        continue
    md += ["", f"## parity ({name}: {os.path.basename(p['weights'])})", "",
           "| check | layer | quantity | max abs diff | tolerance | |", "|---|---:|---|---:|---:|---|"]
    for c in p["checks"]:
        if "max_abs" in c:
            md.append(f"| {c['check']} | {c['layer']} | {c['quantity']} | {c['max_abs']:.3g} | "
                      f"{c['tolerance']:.3g} | {'ok' if c['pass'] else 'FAIL'} |")
        else:
            md.append(f"| {c['check']} | | persons {c['a']} vs {c['b']} | | | {'ok' if c['pass'] else 'FAIL'} |")
    if p["fp16_vs_fp32"]:
        md += ["", "fp16 backbone vs fp32 (CUDA), poses in mm:", "",
               "| layer | max abs | mean abs | max abs logit |", "|---:|---:|---:|---:|"]
        md += [f"| {r['layer']} | {r['max_abs_mm']:.3g} | {r['mean_abs_mm']:.3g} | {r['max_abs_logit']:.3g} |"
               for r in p["fp16_vs_fp32"]]
    for s in p["skipped"]:
        md.append(f"\nskipped: {s}")
if bench:
    md += ["", "## bench (released architecture, median ms per 5-view frame set)", "",
           "| device | precision | graphs | upload | preprocess | backbone | decoder | post | total | sets/s |",
           "|---|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for b in bench:
        m, g = b["median_ms"], b["graphs"]
        gs = "no" if not g["requested"] else f"backbone: {g['backbone'][:80]}; decoder: {g['decoder'][:80]}".replace("|", "/")
        md.append(f"| {b['device_name']} | {b['precision']} | {gs} | {m['upload']:.2f} | {m['preprocess']:.2f} | "
                  f"{m['backbone']:.2f} | {m['decoder']:.2f} | {m['postprocess']:.2f} | {m['total']:.2f} | "
                  f"{b['sets_per_s']:.1f} |")
open(os.path.join(out, "device-check.md"), "w").write("\n".join(md) + "\n")
print("\n".join(md))
sys.exit(0 if report["pass"] else 1)
PY
