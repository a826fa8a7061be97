"""A Python consumer of the pose stream, timed: for every frame, how long after the C++ client
took it from DDS (frame.receive_ns) the Python code had it, and the publish->Python latency.
Run by python/bench/bench_python.sh beside `mvpctl stats` on the same stream; prints one JSON
object. Each frame also gets a little numpy work (the persons' mean neck height), as a real
consumer would do something with it.

    subscriber_bench.py --topic T --count N [--mode iterate|callback] [--loopback]
"""

import argparse
import json
import threading
import time

import numpy as np

import mvpd


def percentile(values, q):
    return float(np.percentile(np.asarray(values, dtype=np.float64), q)) if values else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--topic", required=True)
    ap.add_argument("--count", type=int, required=True)
    ap.add_argument("--mode", choices=("iterate", "callback"), default="iterate")
    ap.add_argument("--timeout", type=float, default=60)
    ap.add_argument("--loopback", action="store_true")
    a = ap.parse_args()

    added_ms, transit_ms, seqs = [], [], []
    work = []
    done = threading.Event()

    def consume(frame):
        now = time.monotonic_ns()
        added_ms.append((now - frame.receive_ns) / 1e6)
        transit_ms.append((now - frame.publish_ns) / 1e6)
        seqs.append(frame.seq)
        if len(frame):
            work.append(float(frame.joints[:, 0, 2].mean()))
        if len(seqs) >= a.count:
            done.set()

    kw = dict(topic=a.topic, loopback=a.loopback)
    start = time.monotonic()
    if a.mode == "iterate":
        with mvpd.Subscriber(**kw) as sub:
            print("ready", flush=True)
            while len(seqs) < a.count:
                frame = sub.next(timeout_s=a.timeout if not seqs else 5.0)
                if frame is None:
                    break
                consume(frame)
            dropped, rejected = sub.dropped, sub.rejected
    else:
        with mvpd.Subscriber(callback=consume, **kw) as sub:
            print("ready", flush=True)
            # Ends after `count` frames, or 5 s without a frame once they came (best effort may
            # lose one), as the iterating consumer does.
            seen = 0
            while not done.wait(5.0):
                if len(seqs) == seen and (seen or time.monotonic() - start > a.timeout):
                    break
                seen = len(seqs)
            dropped, rejected = sub.dropped, sub.rejected
    gaps = sum(1 for x, y in zip(seqs, seqs[1:]) if y != x + 1)
    missing = sum(y - x - 1 for x, y in zip(seqs, seqs[1:]) if y > x + 1)
    print(json.dumps({
        "mode": a.mode,
        "frames": len(seqs),
        "seconds": round(time.monotonic() - start, 2),
        "gaps": gaps,
        "missing": missing,
        "queue_dropped": dropped,
        "rejected": rejected,
        "added_p50_ms": percentile(added_ms, 50),
        "added_p99_ms": percentile(added_ms, 99),
        "added_max_ms": max(added_ms) if added_ms else None,
        "transit_p50_ms": percentile(transit_ms, 50),
        "transit_p99_ms": percentile(transit_ms, 99),
    }), flush=True)


if __name__ == "__main__":
    main()
