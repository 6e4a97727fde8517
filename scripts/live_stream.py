#!/usr/bin/python3
"""Streams a take's detections into `swarmcap live` at a fixed frame rate and
checks that every frame's pose comes back (tests/CMakeLists.txt: live_stream_test;
docs/RESULTS.md: the live latency).

  live_stream.py SWARMCAP TAKE [--rate HZ] [--frames N] [--mode tcp|stdin]
                 [--compare POSES.csv] [--json OUT] [-- LIVE-ARGS...]

The sender writes frame i's rows of TAKE/detections.csv, then an empty line
(which closes the frame), at t0 + i / rate. The receiver reads the JSON
lines. End-to-end latency of a frame: from its empty line being written to
its JSON line being read. Exit 0 when every frame 0..N-1 arrived exactly
once, in order, with a 45-parameter pose and 19 finite markers (and, with
--compare, the pose of every frame poses.csv holds to 1e-8); 1 otherwise.
"""
import argparse
import collections
import csv
import json
import math
import os
import re
import socket
import subprocess
import sys
import threading
import time


def percentile(values, pct):
    if not values:
        return float("nan")
    v = sorted(values)
    pos = pct / 100.0 * (len(v) - 1)
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (pos - lo) * (v[hi] - v[lo])


def read_frames(take, limit):
    rows = collections.defaultdict(list)
    with open(os.path.join(take, "detections.csv")) as f:
        for line in f.read().splitlines()[1:]:
            if line:
                rows[int(line.split(",", 1)[0])].append(line)
    with open(os.path.join(take, "take.json")) as f:
        n = json.load(f)["frames"]
    n = min(n, limit) if limit else n
    return [rows.get(i, []) for i in range(n)]


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        k = argv.index("--")
        argv, extra = argv[:k], argv[k + 1:]
    ap = argparse.ArgumentParser()
    ap.add_argument("swarmcap")
    ap.add_argument("take")
    ap.add_argument("--rate", type=float, default=120.0)
    ap.add_argument("--frames", type=int, default=0)
    ap.add_argument("--mode", choices=["tcp", "stdin"], default="tcp")
    ap.add_argument("--compare")
    ap.add_argument("--json")
    a = ap.parse_args(argv)

    frames = read_frames(a.take, a.frames)
    n = len(frames)
    with open(os.path.join(a.take, "take.json")) as f:
        fps = json.load(f)["fps"]
    cmd = [a.swarmcap, "live", "--cameras", os.path.join(a.take, "cameras.json"), "--subject", a.take,
           "--fps", str(fps)] + (["--listen", "127.0.0.1:0"] if a.mode == "tcp" else ["--stdin"]) + extra
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE if a.mode == "stdin" else subprocess.DEVNULL,
                            stdout=subprocess.PIPE if a.mode == "stdin" else subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=False)
    stderr_lines = []
    port_ready = threading.Event()
    port = [None]

    def read_stderr():
        for raw in proc.stderr:
            line = raw.decode("utf-8", "replace").rstrip("\n")
            stderr_lines.append(line)
            m = re.search(r"listening on 127\.0\.0\.1:(\d+)", line)
            if m:
                port[0] = int(m.group(1))
                port_ready.set()
        port_ready.set()

    threading.Thread(target=read_stderr, daemon=True).start()
    if a.mode == "tcp":
        if not port_ready.wait(120) or port[0] is None:
            proc.kill()
            print("live_stream: swarmcap live did not listen:\n" + "\n".join(stderr_lines), file=sys.stderr)
            return 1
        sock = socket.create_connection(("127.0.0.1", port[0]))
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        send = sock.sendall
        recv_file = sock.makefile("rb")

        def close_send():
            sock.shutdown(socket.SHUT_WR)
    else:
        def send(data):
            proc.stdin.write(data)
            proc.stdin.flush()

        recv_file = proc.stdout

        def close_send():
            proc.stdin.close()

    sent = [None] * n
    received = []  # (time, json)

    def sender():
        t0 = time.monotonic() + 0.05
        send(b"frame,view,u,v\n")
        for i, rows in enumerate(frames):
            delay = t0 + i / a.rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            data = ("\n".join(rows) + "\n\n") if rows else f"{i}\n"
            sent[i] = time.monotonic()  # before the send: the latency is not shortened by the GIL
            send(data.encode())
        close_send()

    st = threading.Thread(target=sender)
    st.start()
    for raw in recv_file:
        received.append((time.monotonic(), json.loads(raw)))
    st.join()
    code = proc.wait(timeout=60)

    errors = []
    if code != 0:
        errors.append(f"swarmcap live exited {code}")
    got = [j["frame"] for _, j in received]
    if got != list(range(n)):
        missing = sorted(set(range(n)) - set(got))
        errors.append(f"frames received: {len(got)} of {n}; missing {missing[:10]}; in order: {got == sorted(got)}")
    for _, j in received:
        if len(j["q"]) != 45 or len(j["markers"]) != 19 or not all(
                v is not None and math.isfinite(v) for m in j["markers"] for v in m):
            errors.append(f"frame {j['frame']}: a pose of {len(j['q'])} parameters, {len(j['markers'])} markers")
            break
        if j["status"] not in ("tracked", "uncertain", "lost", "recovered"):
            errors.append(f"frame {j['frame']}: status {j['status']}")
            break
    if a.compare:
        poses = {}
        with open(a.compare) as f:
            r = csv.reader(f)
            next(r)
            for row in r:
                poses[int(row[0])] = [float(x) for x in row[1:]]
        worst, compared = 0.0, 0
        for _, j in received:
            ref = poses.get(j["frame"])
            if ref is not None:
                compared += 1
                worst = max(worst, max(abs(x - y) for x, y in zip(j["q"], ref)))
        if compared == 0:
            errors.append(f"no frame of {a.compare} was received")
        elif worst > 1e-8:
            errors.append(f"poses differ from {a.compare} by up to {worst:g}")
    e2e = [t - sent[j["frame"]] for t, j in received if 0 <= j["frame"] < n and sent[j["frame"]] is not None]
    e2e_ms = [1000.0 * x for x in e2e[1:]]  # frame 0 includes the automatic initialisation
    server_ms = [j["latency_ms"] for _, j in received][1:]
    solve_ms = [j["solve_ms"] for _, j in received][1:]
    report = {
        "frames": n, "received": len(received), "rate_hz": a.rate, "mode": a.mode,
        "first_frame_ms": 1000.0 * e2e[0] if e2e else None,
        "end_to_end_ms": {"p50": percentile(e2e_ms, 50), "p99": percentile(e2e_ms, 99), "max": max(e2e_ms, default=float("nan"))},
        # after the first second: once the frames queued behind the first one (the automatic initialisation) are out
        "end_to_end_after_1s_ms": {"p50": percentile(e2e_ms[int(a.rate):], 50), "p99": percentile(e2e_ms[int(a.rate):], 99),
                                   "max": max(e2e_ms[int(a.rate):], default=float("nan"))},
        "server_latency_ms": {"p50": percentile(server_ms, 50), "p99": percentile(server_ms, 99)},
        "solve_ms": {"p50": percentile(solve_ms, 50), "p99": percentile(solve_ms, 99)},
        "statuses": dict(collections.Counter(j["status"] for _, j in received)),
        "errors": errors,
    }
    if a.json:
        with open(a.json, "w") as f:
            json.dump(report, f, indent=2)
    print(json.dumps(report))
    for line in stderr_lines:
        print("  live: " + line)
    for e in errors:
        print("live_stream: FAILED: " + e, file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
