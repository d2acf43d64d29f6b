"""The live view's cost, A/B alternated in one run: `cldnav demo --rate-hz 50 --live` with no
viewer, a viewer that reads everything, and a slow viewer (one message per 40 ms, half the rate they come at), in turns of
SEG seconds. Per turn: the daemon's CPU (all its threads, from /proc), the replans' solve time
(from the trace, by stamp), and what the viewer received and lost (gaps in the solves'
plan_sequence). Needs the test extra's packages (websockets, mcap).

    python docs/experiments/live_view_cost.py target/release/cldnav [--turns 6] [--seg 30] [--slow 0.04]
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import socket
import statistics
import subprocess
import tempfile
import threading
import time

from mcap.reader import make_reader
from websockets.sync.client import connect

TICK = os.sysconf("SC_CLK_TCK")


def cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def daemon_pid(demo: int, timeout: float = 20.0) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for task in glob.glob(f"/proc/{demo}/task/*/children"):
            kids = open(task).read().split()
            if kids:
                return int(kids[0])
        time.sleep(0.1)
    raise SystemExit("the demo started no daemon")


def viewer(port: int, stop: threading.Event, pause: float, out: dict) -> None:
    ws = None
    for _ in range(100):
        try:
            ws = connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], open_timeout=2)
            break
        except OSError:
            time.sleep(0.1)
    if ws is None:
        raise SystemExit("no live view")
    with ws:
        channels = {}
        while len(channels) < 3:
            m = json.loads(ws.recv(timeout=5))
            if m.get("op") == "advertise":
                channels.update({c["topic"]: c["id"] for c in m["channels"]})
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": channels[t]} for i, t in enumerate(["/cldnav/solve", "/cldnav/scene", "/cldnav/config"], 1)]}))
        seqs = []
        while not stop.is_set():
            try:
                m = ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            except Exception as e:  # the server disconnected a viewer that stayed behind
                out["closed"] = type(e).__name__
                break
            if isinstance(m, bytes) and m[0] == 1 and int.from_bytes(m[1:5], "little") == 1:
                seqs.append(json.loads(m[13:])["plan_sequence"])
            if pause:
                time.sleep(pause)
        out["received"] = len(seqs)
        out["lost"] = sum(b - a - 1 for a, b in zip(seqs, seqs[1:]) if b > a)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--turns", type=int, default=6, help="rounds of (none, viewer, slow viewer)")
    ap.add_argument("--seg", type=float, default=30.0)
    ap.add_argument("--slow", type=float, default=0.04, help="the slow viewer's pause per message, s")
    a = ap.parse_args()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tempfile.mkdtemp(prefix="live-cost-")
    duration = a.turns * 3 * (a.seg + 3) + 30
    demo = subprocess.Popen([a.binary, "demo", "--rate-hz", "50", "--duration", str(duration), "--out", out,
                             "--live", f"127.0.0.1:{port}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    pid = daemon_pid(demo.pid)
    time.sleep(5)
    turns = []
    for _ in range(a.turns):
        for kind, pause in (("none", None), ("viewer", 0.0), ("slow viewer", a.slow)):
            stop, got = threading.Event(), {}
            t = threading.Thread(target=viewer, args=(port, stop, pause, got)) if pause is not None else None
            if t:
                t.start()
                time.sleep(1)  # connected and subscribed before the turn is timed
            c0, t0 = cpu_s(pid), time.time_ns()
            time.sleep(a.seg)
            c1, t1 = cpu_s(pid), time.time_ns()
            stop.set()
            if t:
                t.join()
            turns.append({"kind": kind, "cpu": (c1 - c0) / a.seg, "from": t0, "to": t1, **got})
    demo.wait()
    solve_ms = {}
    for f in sorted(glob.glob(f"{out}/trace.mcap")):
        for _, _, m in make_reader(open(f, "rb")).iter_messages(topics=["/cldnav/solve"]):
            solve_ms[m.log_time] = json.loads(m.data)["brief"]["solve_ms"]
    print(f"{'turn':<12} {'daemon CPU %':>12} {'solve ms p50':>12} {'p99':>8} {'received':>9} {'lost':>6}")
    for kind in ("none", "viewer", "slow viewer"):
        ts = [t for t in turns if t["kind"] == kind]
        ms = sorted(v for t in ts for k, v in solve_ms.items() if t["from"] <= k < t["to"])
        cpu = statistics.mean(t["cpu"] for t in ts) * 100
        p99 = ms[int(0.99 * (len(ms) - 1))] if ms else float("nan")
        rec = sum(t.get("received", 0) for t in ts)
        lost = sum(t.get("lost", 0) for t in ts)
        closed = sum("closed" in t for t in ts)
        print(f"{kind:<12} {cpu:12.1f} {statistics.median(ms):12.2f} {p99:8.2f} {rec:9d} {lost:6d}"
              + (f"  ({closed} disconnected by the server)" if closed else ""))
        print("  per turn CPU %:", " ".join(f"{t['cpu'] * 100:.1f}" for t in ts))


if __name__ == "__main__":
    main()
