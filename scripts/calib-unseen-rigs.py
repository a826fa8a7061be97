#!/usr/bin/env python3
"""Calibrates synthetic rigs that no project file describes, as a new user would (the table of
docs/calibration.md, "Rigs nobody tuned for"): draws a rig from a seed, writes its rig YAML (every
camera a synthetic charuco source of the 80 mm board), then runs

    mvpctl calib board --squares 7x5 --square-mm 80 --marker-mm 60 --dictionary DICT_5X5_100
    mvpctl record --config rig.yaml --out DIR --frames N
    mvpctl calib solve --recording DIR --board board.yaml -o solved.yaml --report report.json
    mvpctl calib compare --reference rig.yaml --solved solved.yaml --json

and prints one line per rig: cameras, spacing, distance, frames, worst centre / rotation / focal
error, rms, the weakest neighbouring pair and the weak links named.

    scripts/calib-unseen-rigs.py [--mvpctl build/mvpctl/mvpctl] [--work /tmp/unseen] \\
        KIND:SEED[:FRAMES] ...
KIND: ring6 (6 cameras ~60 deg apart, 3.2-4.6 m), corners4 (4 cameras, azimuth gaps 90 +- 12
deg, 3.3-4.4 m), randomN (N cameras, 3-5 m, gaps +-30 %); heights 1.7-2.5 m. Plain python3.
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys


def look_at(centre, target, f, dist, cx_off, cy_off):
    z = [target[i] - centre[i] for i in range(3)]
    n = math.sqrt(sum(v * v for v in z))
    z = [v / n for v in z]
    x = [z[1] * 1 - z[2] * 0, z[2] * 0 - z[0] * 1, 0.0]  # z x (0, 0, 1)
    n = math.sqrt(sum(v * v for v in x))
    x = [v / n for v in x]
    y = [z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]]
    R = [x, y, z]
    t = [-sum(R[i][j] * centre[j] for j in range(3)) for i in range(3)]
    K = [[f, 0, 640 + cx_off], [0, f * 1.001, 360 + cy_off], [0, 0, 1]]
    return K, dist, R, t


def draw(kind, seed):
    rng = random.Random(seed)
    u = rng.uniform
    if kind == "ring6":
        n, lo, hi, az = 6, 3200, 4600, None
        az = [math.radians(60 * i + u(-8, 8)) for i in range(n)]
    elif kind == "corners4":
        # Four cameras around the room, each gap 90 +- 12 degrees (scaled to 360).
        n, lo, hi = 4, 3300, 4400
        gaps = [u(78, 102) for _ in range(4)]
        a0, az = u(0, 360), []
        for g in gaps:
            az.append(math.radians(a0))
            a0 += 360 * g / sum(gaps)
    elif kind.startswith("random"):
        n, lo, hi = int(kind[6:]), 3000, 5000
        gaps = [u(0.7, 1.3) for _ in range(n)]
        a0, az = u(0, 2 * math.pi), []
        for g in gaps:
            az.append(a0)
            a0 += 2 * math.pi * g / sum(gaps)
    else:
        sys.exit("unknown rig kind " + kind)
    cams = []
    for i in range(n):
        r = u(lo, hi)
        centre = [r * math.cos(az[i]), r * math.sin(az[i]), u(1700, 2500)]
        target = [u(-300, 300), u(-300, 300), u(800, 1200)]
        dist = [u(-0.28, -0.10), u(0.02, 0.09), u(-8e-4, 8e-4), u(-8e-4, 8e-4), u(-0.02, 0)]
        cams.append(("tcam%d" % i,) + look_at(centre, target, u(900, 1150), dist, u(-15, 15),
                                              u(-10, 10)))
    spacing = sorted(math.degrees((az[(i + 1) % n] - az[i]) % (2 * math.pi)) for i in range(n))
    return cams, spacing, (lo, hi)


def rig_yaml(name, cams, board, seed):
    out = ["rig:", "  name: %s" % name, "  units: mm", "  axes: z-up", "", "cameras:"]
    for (cam, K, dist, R, t) in cams:
        out += ["  - name: %s" % cam, "    source:", "      type: synthetic",
                "      scene: charuco", "      board: %s" % board, "      seed: %d" % seed,
                "      fps: 10", "      width: 1280", "      height: 720",
                "      pixel_format: rgb24", "    calibration:", "      width: 1280",
                "      height: 720", "      K: %s" % json.dumps(K), "      dist: %s" % json.dumps(dist),
                "      R: %s" % json.dumps(R), "      t: %s" % json.dumps(t)]
    return "\n".join(out) + "\n"


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mvpctl", default="build/mvpctl/mvpctl")
    ap.add_argument("--work", default="/tmp/unseen-rigs")
    ap.add_argument("rigs", nargs="+")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    board = os.path.join(a.work, "board.yaml")
    rc, _, err = run([a.mvpctl, "calib", "board", "--squares", "7x5", "--square-mm", "80",
                      "--marker-mm", "60", "--dictionary", "DICT_5X5_100", "-o", board])
    if rc != 0:
        sys.exit(err)
    for spec in a.rigs:
        parts = spec.split(":")
        kind, seed = parts[0], int(parts[1])
        frames = int(parts[2]) if len(parts) > 2 else 300
        cams, spacing, (lo, hi) = draw(kind, seed)
        d = os.path.join(a.work, "%s-%d-%d" % (kind, seed, frames))
        os.makedirs(d, exist_ok=True)
        rig = os.path.join(d, "rig.yaml")
        with open(rig, "w") as f:
            f.write(rig_yaml("%s-%d" % (kind, seed), cams, board, seed))
        rec = os.path.join(d, "take")
        if not os.path.exists(os.path.join(rec, "rig.yaml")) and os.path.exists(rec):
            subprocess.run(["rm", "-rf", rec])
        if not os.path.exists(rec):
            rc, out, err = run([a.mvpctl, "record", "--config", rig, "--out", rec, "--frames",
                                str(frames)])
            if rc != 0:
                print(spec, "record failed:", err.strip().splitlines()[-1:])
                continue
            recorded = out.strip().splitlines()[-1] if out.strip() else ""
        else:
            recorded = "(existing recording)"
        solved, report = os.path.join(d, "solved.yaml"), os.path.join(d, "report.json")
        rc, out, err = run([a.mvpctl, "calib", "solve", "--recording", rec, "--board", board,
                            "-o", solved, "--report", report, "--quiet"])
        with open(os.path.join(d, "solve.txt"), "w") as f:
            f.write(out + err)
        if rc != 0:
            print("%-14s %d cams: solve exit %d: %s" % (spec, len(cams), rc,
                                                        err.strip().splitlines()[-1:]))
            continue
        rc, out, err = run([a.mvpctl, "calib", "compare", "--reference", rig, "--solved", solved,
                            "--json"])
        cmp = json.loads(out)
        rep = json.load(open(report))
        names = [c["name"] for c in rep["cameras"]]
        # Neighbours: the cameras were drawn in azimuth order.
        shared = {tuple(p["cameras"]): p["shared_frames"] for p in rep["pairs"]}
        nb = [shared.get((names[i], names[(i + 1) % len(names)]),
                         shared.get((names[(i + 1) % len(names)], names[i]), 0))
              for i in range(len(names))]
        worst = cmp.get("worst", cmp)
        print("%-16s %d cams, gaps %.0f-%.0f deg, %.1f-%.1f m, %d frames: centre %.2f mm, "
              "rotation %.3f deg, focal %.3f %%, principal %.2f px, rms %.3f px; neighbours "
              "share %d-%d; sd centre <= %.2f mm, rotation <= %.3f deg; weak links %d%s" %
              (spec, len(cams), spacing[0], spacing[-1], lo / 1000, hi / 1000, frames,
               worst["centre_mm"], worst["rotation_deg"], 100 * worst["focal_rel"],
               worst["principal_px"], rep["rms_px"], min(nb), max(nb),
               max(c["precision"]["centre_sd_mm"] for c in rep["cameras"]),
               max(c["precision"]["rotation_sd_deg"] for c in rep["cameras"]),
               len(rep["weak_links"]),
               (": " + rep["weak_links"][0]["sentence"]) if rep["weak_links"] else ""))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
