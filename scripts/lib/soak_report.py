#!/usr/bin/env python3
"""Helpers of scripts/soak.sh (docs/reliability.md#soak).

  soak_report.py events URL [--every S] [--seconds N]
      reads the viewer's event stream (text/event-stream) and prints one JSON line per S seconds:
      {"t": unix time, "events": events in the interval, "bytes": bytes in the interval}; exits
      1 when the stream cannot be opened or ends early.
  soak_report.py report DIR [--recovery-goal-s 2]
      reads what soak.sh left in DIR, prints the summary, writes DIR/report.json and exits 1
      when a goal is missed (the goals are listed at the top of soak.sh).
"""
import argparse
import datetime
import http.client
import json
import os
import re
import statistics
import sys
import time
import urllib.parse


def events(args):
    url = urllib.parse.urlparse(args.url)
    conn = http.client.HTTPConnection(url.hostname, url.port or 80, timeout=30)
    deadline = time.time() + 60
    while True:  # the viewer may still be starting
        try:
            conn.request("GET", url.path or "/", headers={"Accept": "text/event-stream"})
            resp = conn.getresponse()
            break
        except OSError as e:
            if time.time() > deadline:
                print(f"soak events: cannot open {args.url}: {e}", file=sys.stderr)
                return 1
            time.sleep(0.5)
            conn = http.client.HTTPConnection(url.hostname, url.port or 80, timeout=30)
    if resp.status != 200:
        print(f"soak events: {args.url} answered {resp.status}", file=sys.stderr)
        return 1
    end = time.time() + args.seconds
    next_report = time.time() + args.every
    count = size = 0
    while time.time() < end:
        try:
            line = resp.readline()
        except OSError as e:  # nothing for 30 s: report the silence, keep reading
            line = b""
            print(f"soak events: read failed: {e}", file=sys.stderr)
            return 1
        if not line:
            print("soak events: the stream ended", file=sys.stderr)
            print(json.dumps({"t": time.time(), "events": count, "bytes": size}), flush=True)
            return 1
        size += len(line)
        if line == b"\n":
            count += 1
        if time.time() >= next_report:
            print(json.dumps({"t": time.time(), "events": count, "bytes": size}), flush=True)
            count = size = 0
            next_report += args.every
    return 0


def read_samples(path):
    rows = []
    if not os.path.exists(path):
        return rows
    for line in open(path):
        f = line.rstrip("\n").split("\t")
        if len(f) != 7:
            continue
        rows.append({"t": int(f[1]), "name": f[2], "pid": int(f[3]), "rss_kib": int(f[4]),
                     "fds": int(f[5]), "threads": int(f[6])})
    return rows


def log_times(path, pattern):
    """Unix times of the log lines (spdlog's local-time stamp) that match pattern."""
    out = []
    if not os.path.exists(path):
        return out
    rx = re.compile(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d\.\d{3}) .*" + pattern)
    for line in open(path, errors="replace"):
        m = rx.match(line)
        if m:
            dt = datetime.datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S.%f")
            out.append(time.mktime(dt.timetuple()) + dt.microsecond / 1e6)
    return out


def drift(rows, name, failures, phase):
    """Memory, fds and threads of one long-lived process: the window after the warm-up against
    the last window of the phase."""
    rows = [r for r in rows if r["name"] == name]
    if len(rows) < 4:
        failures.append(f"{phase}: too few samples of {name} ({len(rows)})")
        return None
    pids = {r["pid"] for r in rows}
    if len(pids) != 1:
        failures.append(f"{phase}: {name} changed process ({sorted(pids)})")
    t0, t1 = rows[0]["t"], rows[-1]["t"]
    span = t1 - t0
    warm = min(300, span * 0.1)
    win = min(600, span * 0.25)
    first = [r for r in rows if t0 + warm <= r["t"] < t0 + warm + win]
    last = [r for r in rows if r["t"] > t1 - win]
    med = lambda rs, k: statistics.median(r[k] for r in rs)
    n = len(rows)
    mt = sum(r["t"] for r in rows) / n
    mr = sum(r["rss_kib"] for r in rows) / n
    var = sum((r["t"] - mt) ** 2 for r in rows)
    slope = (sum((r["t"] - mt) * (r["rss_kib"] - mr) for r in rows) / var) if var else 0.0
    d = {
        "samples": n, "minutes": round(span / 60, 1),
        "rss_mib_first": round(med(first, "rss_kib") / 1024, 1),
        "rss_mib_last": round(med(last, "rss_kib") / 1024, 1),
        "rss_mib_max": round(max(r["rss_kib"] for r in rows) / 1024, 1),
        "rss_mib_per_hour": round(slope * 3600 / 1024, 2),
        "fds_first_max": max(r["fds"] for r in first), "fds_last_max": max(r["fds"] for r in last),
        "fds_range": [min(r["fds"] for r in rows), max(r["fds"] for r in rows)],
        "threads_first_max": max(r["threads"] for r in first),
        "threads_last_max": max(r["threads"] for r in last),
        "threads_range": [min(r["threads"] for r in rows), max(r["threads"] for r in rows)],
    }
    growth = d["rss_mib_last"] - d["rss_mib_first"]
    if growth > max(0.05 * d["rss_mib_first"], 8.0):
        failures.append(f"{phase}: {name}'s memory grew {growth:.1f} MiB "
                        f"({d['rss_mib_first']} -> {d['rss_mib_last']} MiB)")
    if d["fds_last_max"] > d["fds_first_max"]:
        failures.append(f"{phase}: {name}'s file descriptors grew "
                        f"({d['fds_first_max']} -> {d['fds_last_max']})")
    if d["threads_last_max"] > d["threads_first_max"]:
        failures.append(f"{phase}: {name}'s threads grew "
                        f"({d['threads_first_max']} -> {d['threads_last_max']})")
    return d


def subscriber(path, failures, phase):
    try:
        s = json.loads(open(path).read().strip().splitlines()[-1])
    except (OSError, ValueError, IndexError):
        failures.append(f"{phase}: no summary from the subscriber in {path}")
        return None
    if s.get("frames", 0) == 0:
        failures.append(f"{phase}: the subscriber received no frame")
    for k in ("gaps", "missing", "restarts"):
        if s.get(k, 0) != 0:
            failures.append(f"{phase}: the reliable subscriber saw {k} {s[k]}")
    return s


def latency(path):
    """Capture->receipt p50 per minute from `mvpctl stats --interval 60` and its least-squares
    slope. Reported, not a goal: the machine is shared, so the figures are not quiet ones."""
    rows = []
    pattern = re.compile(r"^\s*([0-9.]+) s .* capture p50 ([0-9.]+) ms\s+p99 ([0-9.]+) ms")
    try:
        for line in open(path):
            m = pattern.match(line)
            if m:
                rows.append((float(m.group(1)), float(m.group(2)), float(m.group(3))))
    except OSError:
        return None
    if len(rows) < 3:
        return {"minutes": len(rows)}
    n = len(rows)
    mt = sum(r[0] for r in rows) / n
    mp = sum(r[1] for r in rows) / n
    var = sum((r[0] - mt) ** 2 for r in rows)
    slope = sum((r[0] - mt) * (r[1] - mp) for r in rows) / var if var else 0.0
    return {
        "minutes": n,
        "capture_p50_ms_first_10": round(statistics.median(r[1] for r in rows[:10]), 1),
        "capture_p50_ms_last_10": round(statistics.median(r[1] for r in rows[-10:]), 1),
        "capture_p99_ms_max": round(max(r[2] for r in rows), 1),
        "capture_p50_ms_per_hour": round(slope * 3600, 2),
    }


def viewer(out, failures, phase):
    lines = []
    path = os.path.join(out, f"{phase}.events.jsonl")
    if os.path.exists(path):
        for line in open(path):
            try:
                lines.append(json.loads(line))
            except ValueError:
                pass
    v = {"minutes": len(lines), "events": sum(x["events"] for x in lines),
         "mib": round(sum(x["bytes"] for x in lines) / 1048576, 1),
         "min_events_per_minute": min((x["events"] for x in lines), default=0)}
    if not lines:
        failures.append(f"{phase}: the viewer's event stream client reported nothing")
    elif v["min_events_per_minute"] == 0:
        failures.append(f"{phase}: a minute without viewer events")
    try:
        v["server"] = json.load(open(os.path.join(out, f"{phase}.view-stats.json")))
    except (OSError, ValueError):
        failures.append(f"{phase}: no /stats.json from the viewer at the end")
    return v


def flap(out, goal_s, failures):
    ev = [line.split("\t") for line in open(os.path.join(out, "flap.events.tsv")).read().split("\n")
          if line]
    plugs = [float(t) for k, t in ev if k == "plug"]
    unplugs = [float(t) for k, t in ev if k == "unplug"]
    hups = [float(t) for k, t in ev if k == "hup"]
    log = os.path.join(out, "flap.inference.log")
    back = log_times(log, r"camera 'cam4': reconnected")
    reloaded = log_times(log, r"SIGHUP: reloaded")
    recoveries = []
    for i, p in enumerate(plugs):
        nxt = unplugs[i + 1] if i + 1 < len(unplugs) else float("inf")
        after = [t for t in back if p <= t < nxt]
        # The node's own first frame, from its log ("frames flow: ready").
        ready = log_times(os.path.join(out, f"flap.capture-b.{i + 1}.log"), r"frames flow: ready")
        recoveries.append({"cycle": i + 1,
                           "plug_to_reconnected_s": round(after[0] - p, 3) if after else None,
                           "plug_to_node_ready_s": round(ready[0] - p, 3) if ready else None})
    got = [r["plug_to_reconnected_s"] for r in recoveries if r["plug_to_reconnected_s"] is not None]
    missing = [r["cycle"] for r in recoveries if r["plug_to_reconnected_s"] is None]
    slow = [r for r in recoveries if r["plug_to_reconnected_s"] and r["plug_to_reconnected_s"] > goal_s]
    if not plugs:
        failures.append("flap: the camera was never plugged back")
    if missing:
        failures.append(f"flap: cam4 did not come back after plug(s) {missing}")
    if slow:
        failures.append(f"flap: {len(slow)} recoveries over {goal_s} s "
                        f"(max {max(r['plug_to_reconnected_s'] for r in slow)} s)")
    acked = sum(1 for h in hups if any(h <= t < h + 5 for t in reloaded))
    if acked != len(hups):
        failures.append(f"flap: {len(hups) - acked} of {len(hups)} SIGHUPs not acknowledged in 5 s")
    return {"unplugs": len(unplugs), "plugs": len(plugs), "sighups": len(hups),
            "sighups_acknowledged": acked,
            "recovery_s": {"min": min(got, default=None), "median":
                           statistics.median(got) if got else None, "max": max(got, default=None)},
            "cycles": recoveries}


def report(args):
    out = args.dir
    failures = []
    result = {}
    for phase, names in (("steady", ["mvpd", "view"]), ("flap", ["inference", "capture-a", "view"])):
        path = os.path.join(out, f"{phase}.samples.tsv")
        if not os.path.exists(path):
            continue
        rows = read_samples(path)
        r = {"processes": {n: drift(rows, n, failures, phase) for n in names}}
        r["subscriber"] = subscriber(os.path.join(out, f"{phase}.stats.json"), failures, phase)
        r["viewer"] = viewer(out, failures, phase)
        r["latency"] = latency(os.path.join(out, f"{phase}.latency.log"))
        if os.path.exists(os.path.join(out, f"{phase}.died")):
            failures.append(f"{phase}: a node died (see the logs in {out})")
        for rc in ("mvpd", "inference"):
            f = os.path.join(out, f"{phase}.{rc}.rc")
            if os.path.exists(f):
                failures.append(f"{phase}: {rc} exited {open(f).read().strip()} on SIGTERM")
        f = os.path.join(out, f"{phase}.stop_ms")
        if os.path.exists(f):
            r["stop_ms"] = int(open(f).read().strip())
        if phase == "flap":
            r["flap"] = flap(out, args.recovery_goal_s, failures)
            cb = [x for x in rows if x["name"] == "capture-b"]
            if cb:
                r["processes"]["capture-b"] = {
                    "processes": len({x["pid"] for x in cb}),
                    "rss_mib_range": [round(min(x["rss_kib"] for x in cb) / 1024, 1),
                                      round(max(x["rss_kib"] for x in cb) / 1024, 1)]}
        result[phase] = r
    if not result:
        failures.append(f"no samples in {out}")
    result["failures"] = failures
    with open(os.path.join(out, "report.json"), "w") as f:
        json.dump(result, f, indent=1)
    print(json.dumps(result, indent=1))
    if failures:
        print("soak: FAILED:\n  " + "\n  ".join(failures), file=sys.stderr)
        return 1
    print(f"soak: every goal held ({out}/report.json)")
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("events")
    e.add_argument("url")
    e.add_argument("--every", type=float, default=60)
    e.add_argument("--seconds", type=float, default=3600)
    r = sub.add_parser("report")
    r.add_argument("dir")
    r.add_argument("--recovery-goal-s", type=float, default=2.0)
    a = p.parse_args()
    return events(a) if a.cmd == "events" else report(a)


if __name__ == "__main__":
    sys.exit(main())
