#!/usr/bin/env python3
"""Checks for the multi-host demo and tests (docs/multihost.md): JSON lines as `mvpctl echo --json`
and `mvpctl echo --status --json` print them. Standard library only.

  multihost_check.py status --rig R --cameras cam0,cam1 [--lost cam3,cam4] [--out FILE] < statuses
      Picks the newest status of rig R from stdin. Exit 0 when it lists exactly those cameras
      (plus the --lost ones), every listed camera has frames and is streaming (state, when the
      status has one), and every --lost camera is lost (being reconnected) and the
      rig degraded; --min-fps F: every listed camera at F fps or more; --drops-above D: the
      cameras' drops sum to more than D; --any-state: no check of states and frames. Writes that status to FILE. Exit 1 otherwise, with one
      sentence on stderr.
      Exit 0 when FILE holds at least N pose frames, all of rig R, each person with 15 joints
      and a track id >= 1, those detected in the frame (not coasting) centred in the capture volume, and the mean number of persons per
      frame is P +- T (the synthetic people; defaults 3 +- 0.6).
  multihost_check.py compare A B --rig-a RA --rig-b RB [--min-frames K]
                     (--exact | --max-mm M [--min-fraction F])
      Pose frames of rig RA in A and rig RB in B (A and B may be one file) matched by stamp_ns
      (within 50 ms: the same frame set, as the synthetic scenes share a real-time grid); at
      least K common.
      --exact: every common frame's persons identical (bit for bit as printed). --same-persons:
      as many persons in both on every common frame. Otherwise at
      least F (default 0.9) of A's persons lie within M mm (mean over joints) of one of B's.
"""
import argparse
import bisect
import json
import math
import sys

# The synthetic people walk inside the 4.5 m camera circle of config/examples/synthetic-5cam.yaml;
# the demo model errs by ~0.2 m on average and up to ~1 m (world z up, metres on the wire): a box
# for the centres of the detected people of the scene that refuses garbage (metres off the rig).
# Coasting tracks are predictions (they drift with their last velocity) and are not checked.
VOLUME_M = ((-5.5, 5.5), (-5.5, 5.5), (-1.0, 3.0))


def fail(msg):
    print("multihost_check: " + msg, file=sys.stderr)
    sys.exit(1)


def read_lines(stream, what):
    out = []
    for n, line in enumerate(stream, 1):
        line = line.strip()
        if not line:
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as e:
            fail(f"{what}: line {n} is not JSON ({e})")
    return out


def cmd_status(a):
    wanted = [c for c in a.cameras.split(",") if c]
    lost = [c for c in (a.lost or "").split(",") if c]
    statuses = [s for s in read_lines(sys.stdin, "status") if s.get("rig") == a.rig]
    if not statuses:
        fail(f"no status of rig '{a.rig}' received")
    s = statuses[-1]
    names = sorted(c["name"] for c in s.get("cameras", []))
    if names != sorted(wanted + lost):
        fail(f"rig '{a.rig}' status lists cameras {names}, expected {sorted(wanted + lost)}")
    problems = []
    for c in s["cameras"]:
        state = c.get("state")
        if a.any_state:
            continue
        if c["name"] in lost:
            # A camera the pipeline lost and is reconnecting to is reported lost, also while
            # its source is closed between attempts.
            if state is not None and state != "lost":
                problems.append(f"{c['name']} is {state}, expected lost")
            continue
        if c.get("frames", 0) <= 0:
            problems.append(f"{c['name']} has no frames")
        if state is not None and state != "streaming":
            problems.append(f"{c['name']} is {state}")
    for c in s["cameras"]:
        if c["name"] not in lost and a.min_fps is not None and c.get("fps", 0) < a.min_fps:
            problems.append(f"{c['name']} runs at {c.get('fps', 0):.1f} fps (< {a.min_fps})")
    drops = sum(c.get("drops", 0) for c in s["cameras"])
    if a.drops_above is not None and drops <= a.drops_above:
        problems.append(f"{drops} drops over its cameras (expected more than {a.drops_above})")
    if lost and s.get("state") not in ("degraded",):
        problems.append(f"rig state is {s.get('state')}, expected degraded")
    if problems:
        fail(f"rig '{a.rig}': " + "; ".join(problems))
    if a.out:
        with open(a.out, "w") as f:
            f.write(json.dumps(s) + "\n")
    print(json.dumps(s))


def cmd_poses(a):
    with open(a.file) as f:
        frames = read_lines(f, a.file)
    if len(frames) < a.frames:
        fail(f"{a.file}: {len(frames)} pose frames, expected {a.frames}")
    persons = 0
    for n, f in enumerate(frames):
        where = f"{a.file}: frame seq {f.get('seq')}"
        if n >= a.warmup:
            if not f.get("persons"):
                fail(f"{where} has no person (after {a.warmup} frames)")
            persons += len(f["persons"])
        if f.get("rig") != a.rig:
            fail(f"{where} is of rig '{f.get('rig')}', expected '{a.rig}'")
        for p in f.get("persons", []):
            if p.get("id", 0) < 1:
                fail(f"{where} has an untracked person (id {p.get('id')})")
            joints = p.get("joints", [])
            if len(joints) != 15:
                fail(f"{where}: person {p.get('id')} has {len(joints)} joints, expected 15")
            xyz = [(j["x"], j["y"], j["z"]) for j in joints]
            if not all(math.isfinite(v) for q in xyz for v in q):
                fail(f"{where}: person {p.get('id')} has a joint that is not a number")
            # The person's centre (mean of its joints): single joints of the demo model stray by
            # metres at low confidence.
            centre = tuple(sum(q[k] for q in xyz) / len(xyz) for k in range(3))
            if p.get("state") != "coasting" and not all(
                    lo <= v <= hi for v, (lo, hi) in zip(centre, VOLUME_M)):
                fail(f"{where}: person {p.get('id')} is centred at {centre} m, outside the "
                     "capture volume")
    counted = len(frames) - a.warmup
    if counted < 1:
        fail(f"{a.file}: {len(frames)} frames, none after the {a.warmup} warm-up frames")
    mean = persons / counted
    if abs(mean - a.people) > a.tolerance:
        fail(f"{a.file}: {mean:.2f} persons per frame over {counted} frames (after {a.warmup}), "
             f"expected {a.people} +- {a.tolerance} (the synthetic people)")
    print(f"{a.file}: {len(frames)} frames of rig '{a.rig}', {mean:.2f} persons per frame "
          f"(after the first {a.warmup})")


def cmd_compare(a):
    def load(path, rig):
        with open(path) as f:
            frames = {fr["stamp_ns"]: fr for fr in read_lines(f, path) if fr.get("rig") == rig}
        if not frames:
            fail(f"{path} has no frame of rig '{rig}'")
        return frames

    fa, fb = load(a.a, a.rig_a), load(a.b, a.rig_b)
    # Stamps of one instant agree to the clock-offset estimate applied to remote cameras (~0 on
    # one machine); frame sets are a camera period (here 1 s) apart.
    tol = a.stamp_tolerance_ms * 1e6
    sb = sorted(fb)
    pairs = []
    for stamp in sorted(fa):
        i = bisect.bisect_left(sb, stamp)
        near = [sb[j] for j in (i - 1, i) if 0 <= j < len(sb)]
        best = min(near, key=lambda t: abs(t - stamp), default=None)
        if best is not None and abs(best - stamp) <= tol:
            pairs.append((stamp, best))
    common = pairs
    if len(common) < a.min_frames:
        fail(f"{a.a} ({a.rig_a}) and {a.b} ({a.rig_b}) share {len(common)} frames (by stamp_ns), "
             f"expected at least {a.min_frames}")

    def mean_mm(x, y):
        return 1000 * sum(math.dist((p["x"], p["y"], p["z"]), (q["x"], q["y"], q["z"]))
                          for p, q in zip(x["joints"], y["joints"])) / len(x["joints"])

    worst, persons, matched = 0.0, 0, 0
    for stamp, other in common:
        pa, pb = fa[stamp]["persons"], fb[other]["persons"]
        if a.exact:
            # Same detections in the same order, every joint and score bit for bit (as printed).
            if json.dumps(pa) != json.dumps(pb):
                fail(f"frame at stamp {stamp} differs: {len(pa)} persons in {a.a}, {len(pb)} in "
                     f"{a.b}; first person {json.dumps(pa[:1])[:300]} vs {json.dumps(pb[:1])[:300]}")
            persons += len(pa)
            matched += len(pa)
            continue
        if a.same_persons and len(pa) != len(pb):
            # The scores tell a detection that crossed the threshold from frames that differ.
            def scores(persons):
                return sorted(round(p.get("score", math.nan), 6) for p in persons)
            fail(f"frame at stamp {stamp}: {len(pa)} persons in {a.a} ({a.rig_a}), {len(pb)} in "
                 f"{a.b} ({a.rig_b}); scores {scores(pa)} against {scores(pb)}")
        for x in pa:
            persons += 1
            d = min((mean_mm(x, y) for y in pb), default=math.inf)
            if d <= a.max_mm:
                matched += 1
                worst = max(worst, d)
    fraction = matched / persons if persons else 1.0
    if not a.exact and fraction < a.min_fraction:
        fail(f"{len(common)} common frames: {matched} of {persons} persons of {a.a} within "
             f"{a.max_mm} mm (mean over joints) of one in {a.b}, expected {a.min_fraction:.0%}")
    how = "identical" if a.exact else f"{matched}/{persons} persons within {a.max_mm} mm " \
        f"(largest {worst:.1f} mm)"
    print(f"{len(common)} common frames, {persons} persons: {how}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("status")
    s.add_argument("--rig", required=True)
    s.add_argument("--cameras", required=True)
    s.add_argument("--lost")
    s.add_argument("--out")
    s.add_argument("--min-fps", type=float)
    s.add_argument("--any-state", action="store_true")
    s.add_argument("--drops-above", type=int)
    s.set_defaults(run=cmd_status)
    q = sub.add_parser("poses")
    q.add_argument("file")
    q.add_argument("--rig", required=True)
    q.add_argument("--frames", type=int, required=True)
    q.add_argument("--people", type=float, default=3.0)
    # The demo model misses a person, or holds a false one, for seconds at a time, and
    # the synthetic cameras follow the real clock, so which stretch of the scene a run sees
    # varies. `mvpctl predict --first-frame K --frame-stride 1` over 16 stretches of the demo
    # scene, each with a fresh tracker as in scripts/multihost-demo.sh, gave 1.88-3.71 persons
    # per frame over frames 3-19 (2026-12-22; a CI run of the demo saw 1.94), so the default is
    # 3 +- 1.5. It still catches no people and untracked duplicates (the raw output holds 4.7-5.9
    # per frame). A steadier scene may pass less (tworigs_test.sh: +- 1 for one person).
    q.add_argument("--tolerance", type=float, default=1.5)
    q.add_argument("--warmup", type=int, default=3)
    q.set_defaults(run=cmd_poses)
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    c.add_argument("--rig-a", required=True)
    c.add_argument("--rig-b", required=True)
    c.add_argument("--min-frames", type=int, default=1)
    c.add_argument("--stamp-tolerance-ms", type=float, default=50)
    c.add_argument("--exact", action="store_true")
    c.add_argument("--same-persons", action="store_true",
                   help="every common frame has as many persons in A as in B")
    c.add_argument("--max-mm", type=float, default=0)
    c.add_argument("--min-fraction", type=float, default=0.9)
    c.set_defaults(run=cmd_compare)
    a = p.parse_args()
    a.run(a)


if __name__ == "__main__":
    main()
