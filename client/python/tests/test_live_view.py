"""``cldnav daemon --live``: a WebSocket client (the ``websockets`` package, not Foxglove's own
code) speaks Foxglove's protocol to the daemon's live view, subscribes to the solve and scene
channels, and checks that messages arrive while a robot drives and that each one validates
against the schema the server advertised. Every loop is bounded in count and time."""

from __future__ import annotations

import json
import socket
import struct
import time

import jsonschema
from websockets.sync.client import connect

from cldnav_client import Client
from conftest import Daemon, wait_for_answer

SUBPROTOCOL = "foxglove.sdk.v1"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def connect_when_up(url: str, timeout: float = 15.0):
    deadline = time.monotonic() + timeout
    while True:
        try:
            return connect(url, subprotocols=[SUBPROTOCOL], open_timeout=2)
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def schema_of(channel: dict) -> dict:
    return json.loads(channel["schema"])


def test_a_viewer_receives_scenes_and_solves_that_validate(binary, tmp_path):
    port = free_port()
    d = Daemon(binary, "live", extra=("--trace", str(tmp_path / "t.mcap"), "--live", f"127.0.0.1:{port}"))
    try:
        with connect_when_up(f"ws://127.0.0.1:{port}") as ws:
            assert ws.subprotocol == SUBPROTOCOL
            channels = {}
            deadline = time.monotonic() + 10
            while not {"/cldnav/solve", "/cldnav/scene"} <= channels.keys():
                assert time.monotonic() < deadline, f"advertised only {sorted(channels)}"
                msg = ws.recv(timeout=5)
                if isinstance(msg, str) and json.loads(msg).get("op") == "advertise":
                    for c in json.loads(msg)["channels"]:
                        channels[c["topic"]] = c
            for topic in ("/cldnav/solve", "/cldnav/scene"):
                assert channels[topic]["encoding"] == "json" and channels[topic]["schemaEncoding"] == "jsonschema"
            wanted = {1: "/cldnav/solve", 2: "/cldnav/scene"}
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": i, "channelId": channels[t]["id"]} for i, t in wanted.items()]}))
            validators = {i: jsonschema.Draft7Validator(schema_of(channels[t])) for i, t in wanted.items()}
            got = {1: [], 2: []}
            with Client.connect(d.prefix) as c:
                pose = (1.0, 5.0, 0.0)
                for _ in range(40):
                    plan = wait_for_answer(c, c.publish_state(pose))
                    pose = tuple(float(v) for v in plan.states[1])
                    # Drain what has arrived, without waiting long.
                    while True:
                        try:
                            msg = ws.recv(timeout=0.05)
                        except TimeoutError:
                            break
                        if isinstance(msg, bytes) and msg[0] == 1:
                            sub, _log_time = struct.unpack_from("<IQ", msg, 1)
                            if sub in got:
                                got[sub].append(json.loads(msg[13:]))
                    if len(got[1]) >= 20 and got[2]:
                        break
            assert len(got[1]) >= 20, f"{len(got[1])} solves"
            assert got[2], "no scene"
            for sub, messages in got.items():
                for m in messages:
                    errors = list(validators[sub].iter_errors(m))
                    assert not errors, f"{wanted[sub]}: {errors[0].message[:200]}"
            # The solves are the records the file holds: each has its brief, some their plan.
            assert all("brief" in m for m in got[1]) and any("outcome" in m for m in got[1])
            sequences = [m["plan_sequence"] for m in got[1]]
            assert sequences == sorted(sequences), "in order"
    finally:
        assert d.stop() == 0


def test_live_needs_a_trace_and_a_free_address(binary, tmp_path):
    import subprocess

    run = subprocess.run([str(binary), "daemon", "--prefix", "cldnav-pytest-live-alone", "--live"],
                         capture_output=True, text=True, timeout=30)
    assert run.returncode != 0 and "--trace" in run.stderr, run.stderr
    kept = tmp_path / "b.mcap"
    kept.write_bytes(b"an earlier trace")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        busy = s.getsockname()[1]
        run = subprocess.run([str(binary), "daemon", "--prefix", "cldnav-pytest-live-busy", "--trace",
                              str(kept), "--live", f"127.0.0.1:{busy}"],
                             capture_output=True, text=True, timeout=30)
    assert run.returncode != 0 and "live view" in run.stderr, run.stderr
    assert kept.read_bytes() == b"an earlier trace", "a refused start leaves the trace as it was"
