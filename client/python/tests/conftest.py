"""Fixtures: the cldnav binary (``CLDNAV_BIN``, set by tests/tests/python_client.rs), its layout
JSON, and daemons under prefixes of their own (iceoryx2 services are machine-wide)."""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import time
import uuid

import pytest

import iceoryx2 as iox2

from cldnav_client import Client
from cldnav_client.client import _open_event

REPO = pathlib.Path(__file__).resolve().parents[3]


def cldnav_bin() -> pathlib.Path:
    explicit = os.environ.get("CLDNAV_BIN")
    candidates = [pathlib.Path(explicit)] if explicit else []
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    candidates += [target / "debug" / "cldnav", target / "release" / "cldnav"]
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail(f"the cldnav binary is missing (tried {[str(c) for c in candidates]}): build it with cargo build, or set CLDNAV_BIN")


@pytest.fixture(scope="session")
def binary() -> pathlib.Path:
    return cldnav_bin()


@pytest.fixture(scope="session")
def layout(binary) -> dict:
    out = subprocess.run([str(binary), "schema", "layout", "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def unique_prefix(name: str) -> str:
    return f"cldnav-pytest-{os.getpid()}-{name}-{uuid.uuid4().hex[:8]}"


class Daemon:
    """``cldnav daemon --scenario factory`` under its own prefix; stopped with SIGINT."""

    def __init__(self, binary: pathlib.Path, name: str, extra=()):
        self.prefix = unique_prefix(name)
        self.process = subprocess.Popen(
            [str(binary), "daemon", "--scenario", "factory", "--prefix", self.prefix, "--log-level", "error", *extra],
        )
        self.wait_ready()

    def wait_ready(self, timeout: float = 15.0) -> None:
        """Waits until the daemon has created its last port, the plan-ready notifier: from then on
        its subscribers see what is sent and SIGINT stops it cleanly."""
        node = iox2.NodeBuilder.new().signal_handling_mode(iox2.SignalHandlingMode.Disabled).create(iox2.ServiceType.Ipc)
        event = _open_event(node, self.prefix, "plan-ready")
        deadline = time.monotonic() + timeout
        while event.dynamic_config.number_of_notifiers < 1:
            if self.process.poll() is not None:
                raise AssertionError(f"the daemon exited with {self.process.returncode} before it was ready")
            if time.monotonic() > deadline:
                self.stop()
                raise AssertionError(f"the daemon was not ready within {timeout} s")
            time.sleep(0.01)

    def stop(self) -> int:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        return self.process.returncode


@pytest.fixture
def daemon(binary, request):
    d = Daemon(binary, request.node.name.replace("[", "-").replace("]", "")[:40])
    yield d
    code = d.stop()
    assert code == 0, f"the daemon exited with {code}"


@pytest.fixture
def client(daemon):
    with Client.connect(daemon.prefix) as c:
        yield c


def wait_for_answer(client: Client, sequence: int, timeout: float = 5.0):
    """The plan that answers state ``sequence`` (older plans are skipped)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        plan = client.next_plan(timeout=deadline - time.monotonic())
        if plan is not None and plan.state_sequence == sequence:
            return plan
    raise AssertionError(f"no plan answered state {sequence} within {timeout} s")


SQUARE = [(3.0, 3.0), (4.0, 3.0), (4.0, 4.0), (3.0, 4.0)]


def _daemon_trace(binary: pathlib.Path, path: pathlib.Path) -> None:
    """A daemon trace with what the simulator never writes: refused input (a non-finite state,
    a stale one), a robot inside an obstacle, a state with no obstacles at all (infinite
    clearance, written as null), and a second configuration."""
    from cldnav_client import set_scheme_request

    d = Daemon(binary, "trace", extra=("--trace", str(path)))
    try:
        with Client.connect(d.prefix) as c:
            c.publish_obstacles([SQUARE])
            wait_for_answer(c, c.publish_state((1.0, 5.0, 0.0)))
            wait_for_answer(c, c.publish_state((float("nan"), 5.0, 0.0), validate=False))
            wait_for_answer(c, c.publish_state((1.0, 5.0, 0.0), stamp_ns=time.time_ns() - 5_000_000_000))
            wait_for_answer(c, c.publish_state((3.5, 3.5, 0.0)))
            assert c.control(set_scheme_request(2)).accepted
            c.publish_obstacles([])
            wait_for_answer(c, c.publish_state((1.0, 5.0, 0.0)))
    finally:
        code = d.stop()
    assert code == 0, f"the tracing daemon exited with {code}"


@pytest.fixture(scope="session")
def traces(binary, tmp_path_factory) -> list[pathlib.Path]:
    """Recorded traces: ``cldnav sim`` with every scheme on factory and CLD on warehouse, and a
    daemon trace with refused input, a collision and no obstacles."""
    out = tmp_path_factory.mktemp("traces")
    for scenario, scheme in (("factory", "all"), ("warehouse", "cld")):
        subprocess.run(
            [str(binary), "sim", "--scenario", scenario, "--scheme", scheme, "--out", str(out / scenario),
             "--trace", str(out / f"{scenario}.mcap")],
            check=True, capture_output=True,
        )
    _daemon_trace(binary, out / "daemon.mcap")
    paths = sorted(out.glob("*.mcap"))
    assert len(paths) >= 7, paths
    return paths
