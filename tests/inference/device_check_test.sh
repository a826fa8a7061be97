#!/usr/bin/env bash
# scripts/device-check.sh on this CPU-only machine, as far as a CPU allows. Catches:
#  - the inference-only configuration (-DMVPD_INFERENCE_ONLY=ON) reaching for a Debian -dev
#    package that a GPU machine lacks (spdlog, yaml-cpp, OpenCV, Cyclone DDS, Aravis, CLI11,
#    nlohmann_json, GTest) or failing to build against Debian's LibTorch 1.13;
#  - mvpd-infer-check's CPU parity against the r18-3view fixture failing (the tolerances of
#    tests/inference/parity_test.cpp), or against the reference that `prepare` computed;
#  - the script not saying that CUDA is absent, or leaving no device-check.json;
#  - the prepared device inputs outgrowing the 64 MiB the device tool carries;
#  - the benchmark failing on its CPU path (it would otherwise first fail on the GPU machine).
# Usage: device_check_test.sh FULL_BUILD_DIR WORK_DIR FIXTURE_DIR
set -u
full_build=$1 work=$2 fixture=$3
repo=$(cd "$(dirname "$0")/../.." && pwd)
[ -f "$fixture/expected.pt" ] || { echo "skip: fixture $fixture absent"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }
mkdir -p "$work"

"$repo/scripts/device-check.sh" prepare --full-build "$full_build" --fixture "$fixture" \
  --inputs "$work/inputs" --threads 2 || fail "prepare failed"
size=$(du -sb "$work/inputs" | cut -f1)
[ "$size" -lt $((64 * 1024 * 1024)) ] || fail "device inputs are $size bytes, over 64 MiB"

# A cold build of the core on two busy cores can take longer than a GPU machine's 16 cores do.
MVPD_DEVICE_CHECK_BUDGET_S=840 MVPD_DEVICE_CHECK_BUILD_TIMEOUT_S=700 \
  "$repo/scripts/device-check.sh" --inputs "$work/inputs" --out "$work/out" \
  --build-dir "$work/build-infer" --fixture "$fixture" --threads 2
rc=$?
[ -f "$work/out/device-check.json" ] || fail "no device-check.json"
[ $rc = 0 ] || fail "device-check.sh exited $rc (see $work/out/device-check.md)"

leaked=$(grep -E '^(spdlog|yaml-cpp|OpenCV|CycloneDDS|CLI11|nlohmann_json|GTest|PkgConfig)_DIR:' \
  "$work/build-infer/CMakeCache.txt")
[ -z "$leaked" ] || fail "the inference-only configuration looked for: $leaked"
# Direct dependencies only (Debian's libtorch itself pulls in OpenCV): LibTorch and the C/C++
# runtime (the dynamic loader too: thread-local storage reaches it through __tls_get_addr),
# nothing of ours from the Debian -dev packages, except libzip where the machine has it
# (optional: the checkpoint reader then verifies every zip member's CRC-32).
libs=$(readelf -d "$work/build-infer/inference/standalone/mvpd-infer-check" | grep NEEDED |
  grep -vE '\[(libtorch[a-z_]*|libc10[a-z_]*|libstdc\+\+|libm|libgcc_s|libc|libpthread|libdl|libzip|ld-linux[-a-z0-9_]*)\.so')
[ -z "$libs" ] || fail "the inference-only mvpd-infer-check links more than LibTorch: $libs"

# The benchmark's code path (pinned upload, device preprocessing, graph capture refused without
# CUDA) on the CPU with the small fixture architecture: catches a bench that would only fail on
# the GPU machine.
"$work/build-infer/inference/standalone/mvpd-infer-check" bench --model "$work/inputs/r18-3view.model" \
  --device cpu --views 3 --iterations 1 --warmup 0 --raw-width 640 --raw-height 360 --threads 2 \
  --graphs --json "$work/out/bench-cpu-small.json" || fail "bench on the CPU failed"

/usr/bin/python3 - "$work/out/device-check.json" "$work/out/bench-cpu-small.json" <<'PY' || exit 1
import json, sys
r = json.load(open(sys.argv[1]))
def need(cond, what):
    if not cond:
        print("FAIL:", what); sys.exit(1)
need(r["pass"], "device-check.json says pass false")
need(not r["cuda"]["available"] and r["cuda"]["absent_because"], "CUDA absence not reported")
fx, carried = r["parity"]["fixture"], r["parity"]["carried"]
need(fx and fx["pass"] and carried and carried["pass"], "a parity run is missing or failed")
# 3 layers x (poses_mm, poses, logits) + final scores + final persons, all against the fixture.
need(len(fx["checks"]) == 11, f"expected 11 fixture checks, got {len(fx['checks'])}")
need(any("cuda" in s for s in fx["skipped"]), "the CUDA runs were not reported as skipped")
need(r["bench"] == [], "a benchmark ran without CUDA or --cpu-bench")
b = json.load(open(sys.argv[2]))
need(b["median_ms"]["total"] > 0 and b["views"] == 3 and b["net_size"] == [320, 192], "bench figures")
need("CUDA" in b["graphs"]["backbone"], "graph capture without CUDA not explained")
print("ok:", len(fx["checks"]) + len(carried["checks"]), "checks passed; CUDA:", r["cuda"]["absent_because"])
PY
