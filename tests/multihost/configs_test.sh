#!/usr/bin/env bash
# config/examples/multihost/ against the single-host demo it splits (config/examples/demo.yaml,
# calibrations of synthetic-5cam.yaml). Catches: an example that no longer validates (a renamed
# key of service.role / service.frames / source: dds), calibrations of the inference node that
# drift from the demo's (the poses would silently move), model, inference or tracking settings
# that differ from the demo's (the split rig would not be the demo), and an inference camera that
# names a camera its capture node does not have.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
mh="$examples/multihost"
"$MH_MVPCTL" config check "$mh"/capture-a.yaml "$mh"/capture-b.yaml "$mh"/inference.yaml \
  >"$tmp/check.out" 2>&1 || fail "mvpctl config check: $(cat "$tmp/check.out")"

"$MH_MVPCTL" calib show --json "$examples/demo.yaml" >"$tmp/demo-calib.json" ||
  fail "calib show demo.yaml"
"$MH_MVPCTL" calib show --json "$mh/inference.yaml" >"$tmp/mh-calib.json" ||
  fail "calib show inference.yaml"
grep -q '"cam4"' "$tmp/demo-calib.json" || fail "calib show printed no cam4"
cmp -s "$tmp/demo-calib.json" "$tmp/mh-calib.json" ||
  fail "inference.yaml's calibrations differ from demo.yaml's: $(diff "$tmp/demo-calib.json" "$tmp/mh-calib.json" | head -20)"

# The resolved sections (defaults filled in) of the inference node equal the demo's, except the
# sync match (trigger index across hosts).
section() { "$MH_MVPCTL" config show "$1" | awk -v s="$2:" '/^[a-z]/{on=($0==s)} on'; }
for s in inference tracking; do
  [[ "$(section "$examples/demo.yaml" $s | wc -l)" -gt 3 ]] || fail "config show printed no $s section"
  diff <(section "$examples/demo.yaml" $s) <(section "$mh/inference.yaml" $s) >"$tmp/$s.diff" ||
    fail "inference.yaml's $s section differs from demo.yaml's: $(cat "$tmp/$s.diff")"
done
# The model paths resolve to the same files (config show prints them absolute or as written).
grep -q "demo-r18-5view.pth" <(section "$mh/inference.yaml" inference) || fail "not the demo model"

# Every dds camera names a camera of its capture node, with the same name as in the demo.
for n in 0 1 2 3 4; do
  node=a
  ((n >= 3)) && node=b
  grep -q "name: cam$n, source: {type: dds, rig: capture-$node, camera: cam$n}" "$mh/inference.yaml" ||
    fail "inference.yaml: cam$n does not come from capture-$node's cam$n"
  grep -q "name: cam$n, source: {type: synthetic" "$mh/capture-$node.yaml" ||
    fail "capture-$node.yaml has no camera cam$n"
done
# The capture nodes' cameras are the demo's synthetic cameras (same scene: persons, seed, fps).
for n in 0 1 2 3 4; do
  node=a
  ((n >= 3)) && node=b
  want="$(grep -o "name: cam$n, source: {[^}]*}" "$examples/demo.yaml")"
  grep -qF "$want" "$mh/capture-$node.yaml" || fail "capture-$node.yaml's cam$n is not the demo's ($want)"
done
echo "PASS: the multihost examples validate and match the demo"
