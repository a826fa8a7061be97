#!/usr/bin/python3
"""End-to-end acceptance check: `mvpctl infer --raw` on the r18-3view reference fixture.

Runs the real mvpctl binary on the fixture's official config, checkpoint, Panoptic calibration
and PNG images, then compares every decoder layer's logits and poses of all queries with the
authors' outputs in expected.pt (poses within 0.5 mm, logits within 1e-3; the README's aim is
0.05 mm), and the filtered persons with final_scores/final_valid. Also checks that bad input
exits with status 2 and one sentence. Exit 77 = fixture or python3-torch missing (ctest skip).
Usage: check_infer.py MVPCTL FIXTURE_DIR WORK_DIR
"""
import json
import os
import subprocess
import sys

mvpctl, fixture, work = sys.argv[1:4]
if not os.path.exists(os.path.join(fixture, "expected.pt")):
    print("skip: fixture not found at", fixture)
    sys.exit(77)
try:
    import torch
except ImportError:
    print("skip: /usr/bin/python3 has no torch")
    sys.exit(77)

cams = ["00_12", "00_06", "00_23"]
images = [os.path.join(fixture, "images", "view_%d.png" % v) for v in range(3)]
base = [mvpctl, "infer", "--model-config", os.path.join(fixture, "model_config.yaml"),
        "--checkpoint", os.path.join(fixture, "model.pth.tar"),
        "--calibration", os.path.join(fixture, "calibration.json"),
        "--cameras", ",".join(cams), "--threads", "2"]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


os.makedirs(work, exist_ok=True)
expected = torch.load(os.path.join(fixture, "expected.pt"))
# The same cameras as an mvpd rig YAML (written by mvpctl calib import) must give the same poses.
rig = os.path.join(work, "rig.yaml")
proc = subprocess.run([mvpctl, "calib", "import", "--panoptic", os.path.join(fixture, "calibration.json"),
                       "--cameras", ",".join(cams), "-o", rig], capture_output=True, text=True)
check(proc.returncode == 0, "mvpctl calib import exit %d: %s" % (proc.returncode, proc.stderr))
rig_base = base[:base.index("--calibration")] + ["--calibration", rig, "--threads", "2"]
runs = [("exact", base, []), ("device-preprocess", base, ["--device-preprocess"]), ("rig-yaml", rig_base, [])]
for label, command, extra in runs:
    out_path = os.path.join(work, "infer_raw_%s.json" % label)
    proc = subprocess.run(command + ["--images"] + images + ["--raw", "-o", out_path] + extra,
                          capture_output=True, text=True)
    check(proc.returncode == 0, "mvpctl infer %s exit %d: %s" % (label, proc.returncode, proc.stderr))
    if proc.returncode != 0:
        continue
    out = json.load(open(out_path))
    layers = out["layers"]
    check(len(layers) == 3, "3 decoder layers in --raw output")
    worst_pose, worst_logit = 0.0, 0.0
    for l, layer in enumerate(layers):
        logits = torch.tensor(layer["logits"], dtype=torch.float64)
        poses = torch.tensor(layer["poses_mm"], dtype=torch.float64)
        want_logits = expected["pred_logits_%d" % l][0, :, 1].double()
        want_poses = expected["pred_poses_mm_%d" % l].double().view(10, 15, 3)
        check(poses.shape == want_poses.shape, "layer %d poses shape %s" % (l, list(poses.shape)))
        if poses.shape != want_poses.shape:
            continue
        worst_pose = max(worst_pose, (poses - want_poses).abs().max().item())
        worst_logit = max(worst_logit, (logits - want_logits).abs().max().item())
    print("%s: max |pose diff| %.6f mm, max |logit diff| %.3g" % (label, worst_pose, worst_logit))
    check(worst_pose <= 0.5, "poses within 0.5 mm (got %.6f)" % worst_pose)
    check(worst_logit <= 1e-3, "logits within 1e-3 (got %.3g)" % worst_logit)
    # Persons: exactly the queries with final_valid == 0 (score > 0.1), in query order.
    valid = [n for n in range(10) if expected["final_valid"][n].item() == 0]
    persons = out["persons"]
    check(len(persons) == len(valid), "%d persons above threshold (got %d)" % (len(valid), len(persons)))
    for p, n in zip(persons, valid):
        check(abs(p["score"] - expected["final_scores"][n].item()) <= 1e-5, "score of query %d" % n)
        diff = (torch.tensor(p["joints_mm"]).double() - expected["final_poses_mm"][n].double()).abs().max().item()
        check(diff <= 0.5, "joints of query %d within 0.5 mm (got %.6f)" % (n, diff))
        check(len(p["joint_scores"]) == 15 and all(0 <= s <= 1 for s in p["joint_scores"]),
              "15 joint scores in [0, 1]")
    for key in ("preprocess", "backbone", "decoder", "total"):
        check(key in out["timing_ms"], "timing_ms.%s present" % key)

# Bad input: exit 2 and one sentence naming the problem.
bad_cases = [
    (["--images"] + images[:2], "2 images given"),
    (["--images", images[0], images[1], os.path.join(work, "missing.png")], "missing.png"),
    (["--images", images[0], images[1], os.path.join(fixture, "model_config.yaml")], "not a readable image"),
]
small = os.path.join(work, "small.png")
subprocess.run(["/usr/bin/python3", "-c", "import zlib,struct\n"
                "def chunk(t,d): return struct.pack('>I',len(d))+t+d+struct.pack('>I',zlib.crc32(t+d))\n"
                "raw=b''.join(b'\\0'+b'\\x80'*30 for _ in range(8))\n"
                "open('%s','wb').write(b'\\x89PNG\\r\\n\\x1a\\n'+chunk(b'IHDR',struct.pack('>IIBBBBB',10,8,8,2,0,0,0))"
                "+chunk(b'IDAT',zlib.compress(raw))+chunk(b'IEND',b''))" % small], check=True)
bad_cases.append((["--images", images[0], images[1], small], "is 10x8 but camera"))
bad_ckpt = os.path.join(work, "bad.pth")
open(bad_ckpt, "w").write("not a checkpoint")
for args, fragment in bad_cases + [(["--images"] + images, "not a torch.save zip archive")]:
    cmd = base + args
    if fragment.startswith("not a torch"):
        cmd[cmd.index("--checkpoint") + 1] = bad_ckpt
    proc = subprocess.run(cmd, capture_output=True, text=True)
    check(proc.returncode == 2, "exit 2 for %s (got %d)" % (fragment, proc.returncode))
    check(fragment in proc.stderr and proc.stderr.count("\n") == 1,
          "one-line message containing %r (got %r)" % (fragment, proc.stderr))

if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("all end-to-end checks passed")
