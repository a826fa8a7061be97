#!/usr/bin/env bash
# Runs the libFuzzer targets (fuzz/, built by the `fuzz` CMake preset: clang 14, ASan+UBSan).
#
#   scripts/fuzz.sh [--seconds N] [--runs R] [--jobs J] [TARGET...]
#
# Each target runs for N seconds (default 60), or until R executions with --runs (the long runs:
# --seconds 1200 --runs 1000000 stop at 20 minutes or 10^6 executions, whichever comes first),
# on its corpus build-fuzz/corpus/TARGET (kept between runs, grows) plus the read-only seed directories below (examples and fixtures, used in place,
# never copied into the repo), with its dictionary from fuzz/dicts/ when there is one. No TARGET:
# every target, one after the other. A crash leaves its input in build-fuzz/artifacts/TARGET/ and
# the script exits 1 (turn it into a regression test). The machine is shared: nice -n 10 and one
# job unless --jobs says otherwise. MVPD_FUZZ_BUILD_DIR overrides build-fuzz.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
build=${MVPD_FUZZ_BUILD_DIR:-build-fuzz}
shared=${MVPD_SHARED_DIR:-$root/../shared}
seconds=60
runs=
jobs=1
niceness=${MVPD_FUZZ_NICE:-10}
targets=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --seconds) seconds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
all=(fuzz_rig_yaml fuzz_calibration fuzz_eval_input fuzz_model_config fuzz_recording
     fuzz_checkpoint fuzz_checkpoint_index fuzz_dds_sample)
[[ ${#targets[@]} -eq 0 ]] && targets=("${all[@]}")

if [[ ! -f $build/build.ninja ]]; then
  cmake --preset fuzz >/dev/null
fi
nice -n 10 ninja -C "$build" "${targets[@]}"

# Seed directories per target (missing ones are skipped: the fixtures are optional).
seeds() {
  case $1 in
    fuzz_rig_yaml) echo "$build/seeds/fuzz_rig_yaml" ;;
    fuzz_calibration) echo "$build/seeds/fuzz_calibration" ;;
    fuzz_eval_input) echo "$shared/fixtures/eval/panoptic-small" "$shared/fixtures/eval/shelf-small" ;;
    fuzz_model_config) echo "$build/seeds/fuzz_model_config" ;;
    fuzz_recording) echo "$build/seeds/fuzz_recording" ;;
    fuzz_checkpoint) echo "$build/seeds/fuzz_checkpoint" ;;
    fuzz_checkpoint_index) echo "$build/seeds/fuzz_checkpoint" "$build/seeds/fuzz_checkpoint_index" ;;
    fuzz_dds_sample) ;;
  esac
}

# Seeds that must be made rather than pointed at: the calibration importer takes a selector byte
# first; the recording target a length-prefixed index line plus a frame; a small checkpoint.
mkdir -p "$build/seeds/fuzz_calibration" "$build/seeds/fuzz_recording" "$build/seeds/fuzz_checkpoint" \
  "$build/seeds/fuzz_checkpoint_index" \
  "$build/seeds/fuzz_model_config" "$build/seeds/fuzz_rig_yaml"
# Rigs: the examples and the unit template (not the models directory's checkpoint).
for f in config/examples/*.yaml systemd/rig.yaml.in; do
  [[ -f $f ]] && cp -n "$f" "$build/seeds/fuzz_rig_yaml/$(basename "$f")"
done
# Model configs: only the YAML files (the example directory also holds a 27 MiB checkpoint).
for f in config/examples/models/*.yaml tests/inference/data/*.yaml tests/service/data/*.yaml; do
  [[ -f $f ]] && cp -n "$f" "$build/seeds/fuzz_model_config/$(echo "$f" | tr / _)"
done
if [[ -f $shared/fixtures/mvp/r18-3view/calibration.json && ! -f $build/seeds/fuzz_calibration/panoptic ]]; then
  { printf '\x00'; cat "$shared/fixtures/mvp/r18-3view/calibration.json"; } > "$build/seeds/fuzz_calibration/panoptic"
  { printf '\x03'; cat "$root/config/examples/synthetic-5cam.yaml"; } > "$build/seeds/fuzz_calibration/rig"
fi
if [[ ! -f $build/seeds/fuzz_recording/one-set ]]; then
  line='{"set":0,"src":0,"ts":1,"skew":0,"frames":[[0,1,1,0,69]]}'
  printf '%s\n' "$line" > "$build/seeds/fuzz_recording/one-set"
fi
# A tiny checkpoint from the release build's mvpctl (MVPD_BUILD_DIR, default build/), and its
# data.pkl alone for the pickle interpreter of fuzz_checkpoint_index.
release=${MVPD_BUILD_DIR:-build}
if [[ ! -f $build/seeds/fuzz_checkpoint/tiny.pth && -x $release/mvpctl/mvpctl ]]; then
  "$release/mvpctl/mvpctl" model init --model-config tests/service/data/tiny-3view.yaml --fp16 \
    -o "$build/seeds/fuzz_checkpoint/tiny.pth" 2>/dev/null || true
fi
# libFuzzer keeps only the first -max_len bytes of a seed (1 MB here at most), and a cut zip has
# no central directory: the 37 MB tiny.pth alone never gets past the archive check (measured:
# coverage 59 after 10^6 executions). A small torch.save archive of the same shape of content
# (nested dict, float16/float32/int64 tensors, a shared storage) from Debian's python3-torch,
# where it is installed, fits whole.
if [[ ! -f $build/seeds/fuzz_checkpoint/small.pth ]] && /usr/bin/python3 -c 'import torch' 2>/dev/null; then
  /usr/bin/python3 -c 'import sys, torch
torch.manual_seed(0)
w = torch.randn(4, 3)
torch.save({"state_dict": {"backbone.conv1.weight": w.half(), "view_of_it": w[1:],
            "decoder.layers.0.linear1.bias": torch.zeros(8), "steps": torch.arange(5)},
            "epoch": 3, "config": ["r18", 0.5]}, sys.argv[1])' "$build/seeds/fuzz_checkpoint/small.pth" || true
fi
if [[ -f $build/seeds/fuzz_checkpoint/tiny.pth && ! -f $build/seeds/fuzz_checkpoint_index/data.pkl ]]; then
  /usr/bin/python3 -c 'import sys, zipfile
z = zipfile.ZipFile(sys.argv[1])
name = next(n for n in z.namelist() if n.endswith("/data.pkl"))
open(sys.argv[2], "wb").write(z.read(name))' \
    "$build/seeds/fuzz_checkpoint/tiny.pth" "$build/seeds/fuzz_checkpoint_index/data.pkl"
fi

status=0
for t in "${targets[@]}"; do
  corpus=$build/corpus/$t
  artifacts=$build/artifacts/$t/
  mkdir -p "$corpus" "$artifacts"
  dirs=()
  # fuzz/regressions/TARGET: inputs that once crashed a target (checked in; each also has a
  # regression test in its module's tests), replayed first on every run.
  for d in $(seeds "$t") "$root/fuzz/regressions/$t"; do [[ -d $d ]] && dirs+=("$d"); done
  dict=()
  [[ -f fuzz/dicts/$t.dict ]] && dict=(-dict="fuzz/dicts/$t.dict")
  par=()
  [[ -n $runs ]] && par+=(-runs="$runs")
  [[ $jobs -gt 1 ]] && par+=(-jobs="$jobs" -workers="$jobs")  # output then goes to fuzz-N.log
  echo "== $t: ${seconds}s, corpus $corpus, seeds ${dirs[*]:-none}"
  before=$(ls "$artifacts" | wc -l)
  # rss_limit/malloc_limit: a parser that allocates without bound is a finding, not an OOM kill.
  # The fuzzer's own exit status counts too (a crash while loading the corpus, a bad flag), not
  # only a new artifact; its full log stays in $build/logs/$t.log.
  mkdir -p "$build/logs"
  # fuzz/lsan.supp names the one leak inside LibTorch that mvpd cannot free (its comment says
  # why); matching its frame needs the slow unwinder, paid only where LibTorch parses.
  san=(env LSAN_OPTIONS="suppressions=$root/fuzz/lsan.supp:print_suppressions=0")
  [[ $t == fuzz_checkpoint ]] && san+=(ASAN_OPTIONS="fast_unwind_on_malloc=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}")
  rc=0
  nice -n "$niceness" "${san[@]}" "$build/fuzz/$t" -max_total_time="$seconds" "${par[@]}" \
    -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 -print_final_stats=1 \
    -artifact_prefix="$artifacts" "${dict[@]}" "$corpus" "${dirs[@]}" > "$build/logs/$t.log" 2>&1 || rc=$?
  grep -E '^(#[0-9]+.*(DONE|INITED)|stat::|==[0-9]+==ERROR|SUMMARY|.*artifact)' "$build/logs/$t.log" || true
  if [[ $(ls "$artifacts" | wc -l) -gt $before || $rc -ne 0 ]]; then
    echo "== $t: FAILED (exit $rc): $(ls -t "$artifacts" | head -1) in $artifacts; log $build/logs/$t.log" >&2
    status=1
  fi
done
exit $status
