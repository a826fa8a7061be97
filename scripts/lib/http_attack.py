"""Attacks an HTTP server on 127.0.0.1:PORT and times 20 GET probes of PATH (connect to close).

Used by scripts/http-attack.sh (not part of the test suite; http.HttpAttackTest.* is the test).
Loopback only. MODE: slowloris (300 connections, one header line per second each, reconnecting),
bodies (8 connections POSTing bodies declared as 100 MB, reconnecting), flood (waves of 10,000
connections held open). Each attack ends when the probes are done (bounded loops).
"""
import multiprocessing
import resource
import socket
import sys
import threading
import time

port, mode = int(sys.argv[1]), sys.argv[2]
path = sys.argv[3] if len(sys.argv) > 3 else "/healthz"
# The attack runs in a child process: probes sharing a GIL with the attackers would wait for it
# between connect() and send(), which no real probe does.
done = multiprocessing.Event()


def connect():
    return socket.create_connection(("127.0.0.1", port), timeout=20)


def probe():
    t0 = time.monotonic()
    s = connect()
    s.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n".encode())
    data = b""
    while chunk := s.recv(65536):
        data += chunk
    s.close()
    return (time.monotonic() - t0) * 1000, data[:12].decode(errors="replace")


def slowloris():
    def open_one():
        try:
            c = connect()
            c.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n")
            return c
        except OSError:
            return None

    conns = [open_one() for _ in range(300)]
    for r in range(15):
        if done.is_set():
            break
        for i, c in enumerate(conns):
            try:
                c.sendall(f"X-{r}: 1\r\n".encode())
            except (OSError, AttributeError):
                conns[i] = open_one()
        done.wait(1.0)


def bodies():
    chunk = b"x" * 65536
    while not done.is_set():
        try:
            c = connect()
            c.settimeout(5)
            c.sendall(b"POST /healthz HTTP/1.1\r\nHost: x\r\nContent-Length: 104857600\r\n\r\n")
            for _ in range(1600):
                if done.is_set():
                    break
                c.sendall(chunk)
        except OSError:
            pass


def flood():
    hard = resource.getrlimit(resource.RLIMIT_NOFILE)[1]
    resource.setrlimit(resource.RLIMIT_NOFILE, (min(12000, hard), hard))
    for _ in range(4):
        conns = []
        for _ in range(10000):
            if done.is_set():
                break
            try:
                conns.append(connect())
            except OSError:
                pass
        done.wait(0.5)
        for c in conns:
            c.close()
        if done.is_set():
            break


def attack():
    attackers = {"slowloris": [slowloris], "bodies": [bodies] * 8, "flood": [flood]}[mode]
    threads = [threading.Thread(target=f, daemon=True) for f in attackers]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


child = multiprocessing.Process(target=attack)
child.start()
time.sleep(0.3 if mode == "flood" else 2.0)
results = []
for _ in range(20):
    results.append(probe())
    time.sleep(0.05 if mode == "flood" else 0.2)
done.set()
child.join()
ms = sorted(r[0] for r in results)
print(f"{mode}: {path} 20 probes: median {ms[10]:.1f} ms, max {ms[-1]:.1f} ms, "
      f"statuses {sorted(set(r[1] for r in results))}")
