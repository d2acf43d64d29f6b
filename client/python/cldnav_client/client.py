"""The Python client of the cldnav daemon, on the official ``iceoryx2`` package: the verbs of
the Rust client crate (``client/src/lib.rs``) over the same services with the same settings.

Samples are written in place into loaned shared memory; a received plan is copied once out of
shared memory into numpy arrays (7.5 kB), so a :class:`Plan` stays valid after the sample is
released.
"""

from __future__ import annotations

import ctypes
import dataclasses
import math
import time
from typing import Iterable, Optional, Sequence

import iceoryx2 as iox2
import numpy as np

from . import wire
from .wire import (
    MAX_COORDINATE,
    MAX_OBSTACLE_GROWTH,
    MAX_OBSTACLE_SPEED,
    MAX_OBSTACLE_YAW_RATE,
    MAX_OBSTACLES,
    MAX_SENSORS,
    MAX_VERTICES,
    MAX_WAYPOINTS,
    SERVICES,
    ControlKind,
    ControlRequest,
    ControlResponse,
    ObstacleSample,
    PlanSample,
    PlanStatus,
    Progress,
    SchemeCode,
    StateSample,
)


class CldnavError(Exception):
    """Every error of this package."""


class ConnectError(CldnavError):
    """A service or port could not be opened; ``service`` names it, ``cause`` is iceoryx2's error."""

    def __init__(self, service: str, what: str, cause: BaseException):
        super().__init__(f"cannot open {what} on {service}: {type(cause).__name__}: {cause}")
        self.service = service
        self.cause = cause


class RobotConnectedError(CldnavError):
    """Another live process already publishes states on ``prefix``: one robot per prefix (the
    daemon plans only the first robot's states; a second one's would be dropped)."""

    def __init__(self, prefix: str):
        super().__init__(
            f'another robot is connected to prefix "{prefix}" (a live process publishes its states there); '
            "one robot per prefix: stop it, or use another prefix"
        )
        self.prefix = prefix


class InvalidSampleError(CldnavError, ValueError):
    """A sample refused before sending; ``field`` names the offending field (as the daemon would)."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


class TransportError(CldnavError):
    """iceoryx2 failed to loan, send, receive or notify on ``service``."""

    def __init__(self, service: str, operation: str, cause: BaseException):
        super().__init__(f"cannot {operation} on {service}: {type(cause).__name__}: {cause}")
        self.service = service
        self.operation = operation
        self.cause = cause


class ProtocolError(CldnavError):
    """A received sample carries a value this client does not know (``field`` names it)."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field


class PlanRefusedError(CldnavError):
    """The daemon answered with ``BAD_INPUT`` or ``STALE_INPUT``; ``reason`` is its explanation,
    which names the refused field (for example ``state sample 3 refused: state.pose is not a
    finite number``)."""

    def __init__(self, status: PlanStatus, reason: str):
        super().__init__(f"{status.name}: {reason}")
        self.status = status
        self.reason = reason


class NoServerError(CldnavError):
    """No daemon serves control requests under this prefix."""


class ControlTimeoutError(CldnavError, TimeoutError):
    """No control response within the timeout."""


@dataclasses.dataclass(frozen=True)
class Plan:
    """A plan, copied out of shared memory. Arrays hold the steps in use only."""

    epoch: int
    sequence: int
    state_epoch: int
    state_sequence: int
    stamp_ns: int
    received_ns: int
    config_version: int
    solve_us: int
    """Wall time of the replan, microseconds."""
    deadline_cut_short: bool
    """The deadline stopped MM early (``DEGRADED`` with reason ``deadline``, or ``UNSAFE``)."""
    deadline_overran: bool
    """The replan took longer than its deadline all the same."""
    status: PlanStatus
    progress: Progress
    """The planner's progress monitor: ``STALLED`` comes with status ``STALLED`` (unless the plan
    has a worse status of its own), ``WAITING`` with the plan's own status (a mover to let pass).
    A byte this client does not know reads as ``UNKNOWN``."""
    mm_iterations: int
    horizon: int
    reason: str
    objective: dict
    states: np.ndarray
    """``(horizon + 1, 3)``: ``s_0 .. s_H`` as ``(x, y, theta)``, world frame."""
    controls: np.ndarray
    """``(horizon, 2)``: ``u_0 .. u_{H-1}`` as ``(v, psi)``."""
    clearance: np.ndarray
    """``(horizon,)``: exact clearance of steps ``1..=H``, metres."""
    rates: np.ndarray
    """``(sensors, horizon)``: predicted spectral efficiency, bit/s/Hz."""

    @property
    def followable(self) -> bool:
        """Whether the plan carries controls to apply (every status but the refusals)."""
        return self.status not in (PlanStatus.BAD_INPUT, PlanStatus.STALE_INPUT) and self.horizon > 0

    def check(self) -> "Plan":
        """Returns the plan, or raises :class:`PlanRefusedError` for a refusal."""
        if self.status in (PlanStatus.BAD_INPUT, PlanStatus.STALE_INPUT):
            raise PlanRefusedError(self.status, self.reason)
        return self

    @staticmethod
    def from_wire(p: PlanSample) -> "Plan":
        """Copies a plan out of a (shared-memory) wire sample."""
        try:
            status = PlanStatus(p.status)
        except ValueError:
            raise ProtocolError("plan.status", f"unknown status code {p.status}") from None
        h = min(int(p.horizon), wire.MAX_HORIZON)
        sensors = min(int(p.sensors), MAX_SENSORS)
        states = np.ctypeslib.as_array(p.states)
        return Plan(
            epoch=p.epoch,
            sequence=p.sequence,
            state_epoch=p.state_epoch,
            state_sequence=p.state_sequence,
            stamp_ns=p.stamp_ns,
            received_ns=p.received_ns,
            config_version=p.config_version,
            solve_us=p.solve_us,
            deadline_cut_short=bool(p.deadline & wire.DEADLINE_CUT_SHORT),
            deadline_overran=bool(p.deadline & wire.DEADLINE_OVERRAN),
            status=status,
            progress=Progress(p.progress) if p.progress in Progress._value2member_map_ else Progress.UNKNOWN,
            mm_iterations=p.mm_iterations,
            horizon=h,
            reason=wire.read_text(p.reason, p.reason_len),
            objective={name: getattr(p.objective, name) for name, _ in wire.ObjectiveWire._fields_},
            states=np.array(states[: h + 1] if h > 0 else states[:0]),
            controls=np.array(np.ctypeslib.as_array(p.controls)[:h]),
            clearance=np.array(np.ctypeslib.as_array(p.clearance)[:h]),
            rates=np.array(np.ctypeslib.as_array(p.rates)[:sensors, :h]),
        )


@dataclasses.dataclass(frozen=True)
class ControlResult:
    """The daemon's answer to a control request."""

    accepted: bool
    config_version: int
    message: str


def _coordinates(field: str, values: Iterable[float]) -> None:
    for v in values:
        if not math.isfinite(v):
            raise InvalidSampleError(field, "is not a finite number")
        if abs(v) > MAX_COORDINATE:
            raise InvalidSampleError(field, f"is beyond {MAX_COORDINATE:g} m")


def validate_state(pose: Sequence[float], control: Sequence[float]) -> None:
    """Checks a state as the daemon will: 3 + 2 finite numbers within ``MAX_COORDINATE``."""
    if len(pose) != 3:
        raise InvalidSampleError("state.pose", f"needs 3 numbers (x, y, theta), got {len(pose)}")
    if len(control) != 2:
        raise InvalidSampleError("state.control", f"needs 2 numbers (v, psi), got {len(control)}")
    _coordinates("state.pose", pose)
    _coordinates("state.control", control)


def validate_obstacles(polygons: Sequence[np.ndarray]) -> None:
    """Checks capacities, vertex counts and numbers; convexity is the daemon's to check (its
    refusal names the obstacle and vertex)."""
    if len(polygons) > MAX_OBSTACLES:
        raise InvalidSampleError("obstacles", f"{len(polygons)} obstacles exceed the capacity of {MAX_OBSTACLES}")
    for i, p in enumerate(polygons):
        if p.ndim != 2 or p.shape[1] != 2:
            raise InvalidSampleError(f"obstacles[{i}]", f"needs vertices as (n, 2), got shape {p.shape}")
        if len(p) > MAX_VERTICES:
            raise InvalidSampleError(
                f"obstacles[{i}]", f"has {len(p)} vertices, over the capacity of {MAX_VERTICES}"
            )
        if len(p) < 3:
            raise InvalidSampleError(f"obstacles[{i}]", f"has {len(p)} vertices; a polygon needs at least 3")
        for j, v in enumerate(p):
            _coordinates(f"obstacles[{i}].vertices[{j}]", v)


def validate_motions(motions: Sequence[Sequence[float]], count: int) -> None:
    """Checks motions ``(vx, vy, yaw_rate, growth)`` as the daemon will: one per polygon, every
    field finite, speed ``|(vx, vy)|`` at most ``MAX_OBSTACLE_SPEED``, ``|yaw_rate|`` at most
    ``MAX_OBSTACLE_YAW_RATE``, growth in ``[0, MAX_OBSTACLE_GROWTH]``; the error names the field
    (``obstacles[1].motion.yaw_rate``)."""
    if len(motions) != count:
        raise InvalidSampleError("obstacles.motion", f"{len(motions)} motions given for {count} polygons")
    for i, m in enumerate(motions):
        if len(m) != 4:
            raise InvalidSampleError(f"obstacles[{i}].motion", f"needs 4 numbers (vx, vy, yaw_rate, growth), got {len(m)}")
        vx, vy, yaw_rate, growth = (float(v) for v in m)
        for name, v in (("vx", vx), ("vy", vy), ("yaw_rate", yaw_rate), ("growth", growth)):
            if not math.isfinite(v):
                raise InvalidSampleError(f"obstacles[{i}].motion.{name}", "is not a finite number")
        if math.hypot(vx, vy) > MAX_OBSTACLE_SPEED:
            raise InvalidSampleError(f"obstacles[{i}].motion.velocity", f"speed exceeds {MAX_OBSTACLE_SPEED:g} m/s")
        if abs(yaw_rate) > MAX_OBSTACLE_YAW_RATE:
            raise InvalidSampleError(
                f"obstacles[{i}].motion.yaw_rate", f"exceeds {MAX_OBSTACLE_YAW_RATE:g} rad/s in magnitude"
            )
        if not 0.0 <= growth <= MAX_OBSTACLE_GROWTH:
            raise InvalidSampleError(f"obstacles[{i}].motion.growth", f"must lie in [0, {MAX_OBSTACLE_GROWTH:g}]")


def _service_name(prefix: str, leaf: str):
    name = f"{prefix}/{leaf}"
    try:
        return iox2.ServiceName.new(name)
    except Exception as e:  # iceoryx2 raises its own exception types
        raise ConnectError(name, "the service name", e) from e


def _open_pub_sub(node, prefix: str, leaf: str, payload):
    s = SERVICES[leaf]["settings"]
    name = f"{prefix}/{leaf}"
    try:
        return (
            node.service_builder(_service_name(prefix, leaf))
            .publish_subscribe(payload)
            .enable_safe_overflow(bool(s["safe_overflow"]))
            .subscriber_max_buffer_size(s["subscriber_max_buffer_size"])
            .subscriber_max_borrowed_samples(s["subscriber_max_borrowed_samples"])
            .history_size(s["history_size"])
            .max_publishers(s["max_publishers"])
            .max_subscribers(s["max_subscribers"])
            .max_nodes(s["max_nodes"])
            .open_or_create()
        )
    except Exception as e:
        raise ConnectError(name, "the publish-subscribe service", e) from e


def _open_control(node, prefix: str):
    s = SERVICES["control"]["settings"]
    name = f"{prefix}/control"
    try:
        return (
            node.service_builder(_service_name(prefix, "control"))
            .request_response(ControlRequest, ControlResponse)
            .enable_fire_and_forget_requests(bool(s["fire_and_forget_requests"]))
            .enable_safe_overflow_for_requests(bool(s["safe_overflow_for_requests"]))
            .enable_safe_overflow_for_responses(bool(s["safe_overflow_for_responses"]))
            .max_active_requests_per_client(s["max_active_requests_per_client"])
            .max_borrowed_responses_per_pending_response(s["max_borrowed_responses_per_pending_response"])
            .max_clients(s["max_clients"])
            .max_loaned_requests(s["max_loaned_requests"])
            .max_nodes(s["max_nodes"])
            .max_response_buffer_size(s["max_response_buffer_size"])
            .max_servers(s["max_servers"])
            .open_or_create()
        )
    except Exception as e:
        raise ConnectError(name, "the request-response service", e) from e


def _open_event(node, prefix: str, leaf: str):
    s = SERVICES[leaf]["settings"]
    name = f"{prefix}/{leaf}"
    try:
        return (
            node.service_builder(_service_name(prefix, leaf))
            .event()
            .event_id_max_value(s["event_id_max_value"])
            .max_listeners(s["max_listeners"])
            .max_notifiers(s["max_notifiers"])
            .max_nodes(s["max_nodes"])
            .open_or_create()
        )
    except Exception as e:
        raise ConnectError(name, "the event service", e) from e


def _port(service: str, what: str, create):
    try:
        return create()
    except Exception as e:
        raise ConnectError(service, what, e) from e


class Client:
    """A connection to one daemon, identified by its service prefix. Use :meth:`connect`."""

    def __init__(self, prefix: str, node):
        self.prefix = prefix
        self._node = node
        state_service = _open_pub_sub(node, prefix, "state", StateSample)
        self._state = _port(f"{prefix}/state", "a publisher", state_service.publisher_builder().create)
        # One robot per prefix, as the Rust client: dead processes' ports are removed first.
        if state_service.dynamic_config.number_of_publishers > 1:
            state_service.try_cleanup_dead_nodes()
            if state_service.dynamic_config.number_of_publishers > 1:
                self._state.delete()
                raise RobotConnectedError(prefix)
        self._obstacles = _port(
            f"{prefix}/obstacles", "a publisher", _open_pub_sub(node, prefix, "obstacles", ObstacleSample).publisher_builder().create
        )
        self._plans = _port(f"{prefix}/plan", "a subscriber", _open_pub_sub(node, prefix, "plan", PlanSample).subscriber_builder().create)
        self._control = _port(f"{prefix}/control", "a client", _open_control(node, prefix).client_builder().create)
        self._wake = _port(f"{prefix}/wake", "a notifier", _open_event(node, prefix, "wake").notifier_builder().create)
        self._plan_ready = _port(
            f"{prefix}/plan-ready", "a listener", _open_event(node, prefix, "plan-ready").listener_builder().create
        )
        self.epoch = time.time_ns()
        self._state_sequence = 0
        self._obstacle_sequence = 0

    @classmethod
    def connect(cls, prefix: str = wire.DEFAULT_PREFIX) -> "Client":
        """Opens the daemon's services under ``prefix``. The daemon need not run yet: samples
        published before it starts reach it as history. Ctrl-C stays Python's
        (``KeyboardInterrupt``): iceoryx2's own signal handling is disabled for this node.
        iceoryx2 logs at ``IOX2_LOG_LEVEL`` if set, otherwise errors only."""
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        try:
            node = (
                iox2.NodeBuilder.new()
                .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
                .create(iox2.ServiceType.Ipc)
            )
        except Exception as e:
            raise ConnectError(prefix, "an iceoryx2 node", e) from e
        return cls(prefix, node)

    def _notify(self, event_id: int) -> None:
        try:
            self._wake.notify_with_custom_event_id(iox2.EventId.new(event_id))
        except Exception as e:
            raise TransportError(f"{self.prefix}/wake", "notify", e) from e

    def publish_state(
        self,
        pose: Sequence[float],
        control: Sequence[float] = (0.0, 0.0),
        stamp_ns: Optional[int] = None,
        validate: bool = True,
    ) -> int:
        """Publishes the measured state ``pose = (x, y, theta)`` with the control being applied
        ``(v, psi)``, stamped now unless ``stamp_ns`` is given; returns its sequence number.
        ``validate=False`` sends numbers the daemon will refuse (for tests)."""
        pose = [float(v) for v in pose]
        control = [float(v) for v in control]
        if validate:
            validate_state(pose, control)
        service = f"{self.prefix}/state"
        try:
            loan = self._state.loan_uninit()
        except Exception as e:
            raise TransportError(service, "loan a sample", e) from e
        s = ctypes.cast(loan.payload_ptr, ctypes.POINTER(StateSample)).contents
        self._state_sequence += 1
        s.epoch = self.epoch
        s.sequence = self._state_sequence
        s.stamp_ns = time.time_ns() if stamp_ns is None else int(stamp_ns)
        s.pose[:] = pose[:3] + [0.0] * (3 - len(pose[:3]))
        s.control[:] = control[:2] + [0.0] * (2 - len(control[:2]))
        try:
            loan.assume_init().send()
        except Exception as e:
            raise TransportError(service, "send", e) from e
        self._notify(wire.WAKE_STATE)
        return self._state_sequence

    def publish_obstacles(
        self,
        polygons: Sequence[Sequence[Sequence[float]]],
        motions: Optional[Sequence[Sequence[float]]] = None,
        validate: bool = True,
    ) -> int:
        """Publishes the current obstacles, convex polygons as ``(n, 2)`` vertex arrays in the
        world frame, and how each moves (``motions``: ``None`` for all static, otherwise one
        ``(vx, vy, yaw_rate, growth)`` per polygon, valid now), written in place into shared
        memory; returns the sample's sequence number. Over a capacity, or with a bad motion, it
        raises :class:`InvalidSampleError` and sends nothing."""
        arrays = [np.asarray(p, dtype=np.float64) for p in polygons]
        moving = [tuple(float(v) for v in m) for m in motions] if motions is not None else None
        if validate:
            validate_obstacles(arrays)
            if moving is not None:
                validate_motions(moving, len(arrays))
        elif len(arrays) > MAX_OBSTACLES or any(len(a) > MAX_VERTICES for a in arrays):
            raise InvalidSampleError("obstacles", "over the wire's capacity; cannot be written even unvalidated")
        if moving is not None and (len(moving) != len(arrays) or any(len(m) != 4 for m in moving)):
            raise InvalidSampleError("obstacles.motion", "needs one (vx, vy, yaw_rate, growth) per polygon")
        service = f"{self.prefix}/obstacles"
        try:
            loan = self._obstacles.loan_uninit()
        except Exception as e:
            raise TransportError(service, "loan a sample", e) from e
        ctypes.memset(loan.payload_ptr, 0, ctypes.sizeof(ObstacleSample))
        o = ctypes.cast(loan.payload_ptr, ctypes.POINTER(ObstacleSample)).contents
        o.count = len(arrays)
        for i, (slot, a) in enumerate(zip(o.polygons, arrays)):
            slot.vertex_count = len(a)
            if len(a):
                np.ctypeslib.as_array(slot.vertices)[: len(a)] = a.reshape(len(a), -1)[:, :2]
            if moving is not None:
                slot.motion.vx, slot.motion.vy, slot.motion.yaw_rate, slot.motion.growth = moving[i]
        self._obstacle_sequence += 1
        o.epoch = self.epoch
        o.sequence = self._obstacle_sequence
        o.stamp_ns = time.time_ns()
        try:
            loan.assume_init().send()
        except Exception as e:
            raise TransportError(service, "send", e) from e
        self._notify(wire.WAKE_OBSTACLES)
        return self._obstacle_sequence

    def received_plans(self) -> list[Plan]:
        """Every plan received and not yet returned, oldest first (at most the subscriber's
        buffer of 4; older ones were overwritten)."""
        plans = []
        while True:
            try:
                sample = self._plans.receive()
            except Exception as e:
                raise TransportError(f"{self.prefix}/plan", "receive", e) from e
            if sample is None:
                return plans
            plans.append(Plan.from_wire(sample.payload().contents))
            sample.delete()

    def latest_plan(self) -> Optional[Plan]:
        """The newest plan already received, if any (drains older ones)."""
        plans = self.received_plans()
        return plans[-1] if plans else None

    def next_plan(self, timeout: float = 1.0) -> Optional[Plan]:
        """Waits up to ``timeout`` seconds for a plan not returned before; returns the newest,
        or ``None`` when none came."""
        deadline = time.monotonic() + timeout
        while True:
            # Clear the listener before receiving, so that a notification for a plan that
            # arrives meanwhile is not lost.
            try:
                self._plan_ready.try_wait()
            except Exception as e:
                raise TransportError(f"{self.prefix}/plan-ready", "wait", e) from e
            plan = self.latest_plan()
            if plan is not None:
                return plan
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            try:
                self._plan_ready.timed_wait(iox2.Duration.from_secs_f64(left))
            except Exception as e:
                raise TransportError(f"{self.prefix}/plan-ready", "wait", e) from e

    def control(self, request: ControlRequest, timeout: float = 1.0) -> ControlResult:
        """Sends a control request (see :func:`set_scheme_request` and friends) and waits up to
        ``timeout`` seconds for the daemon's answer."""
        service = f"{self.prefix}/control"
        deadline = time.monotonic() + timeout
        while True:
            try:
                pending = self._control.send_copy(request)
            except Exception as e:
                raise TransportError(service, "send the request", e) from e
            # A request sent while no server is connected is dropped silently: check, retry.
            if pending.number_of_server_connections == 0:
                if time.monotonic() >= deadline:
                    raise NoServerError(f"no daemon is serving control requests on {service}")
                time.sleep(0.005)
                continue
            self._notify(wire.WAKE_CONTROL)
            while True:
                try:
                    response = pending.receive()
                except Exception as e:
                    raise TransportError(service, "receive the response", e) from e
                if response is not None:
                    r = response.payload().contents
                    result = ControlResult(
                        accepted=bool(r.accepted),
                        config_version=r.config_version,
                        message=wire.read_text(r.message, r.message_len),
                    )
                    response.delete()
                    return result
                if time.monotonic() >= deadline:
                    raise ControlTimeoutError(f"no response on {service} within {timeout} s")
                time.sleep(0.0002)

    def close(self) -> None:
        """Releases the ports and the node (also done when the client is garbage-collected)."""
        for port in ("_plan_ready", "_wake", "_control", "_plans", "_obstacles", "_state"):
            p = getattr(self, port, None)
            if p is not None:
                p.delete()
                setattr(self, port, None)
        self._node = None

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def control_request(kind: ControlKind) -> ControlRequest:
    """A blank control request of ``kind`` (every other field zero)."""
    r = ControlRequest()
    r.kind = int(kind)
    return r


def set_scheme_request(scheme: SchemeCode) -> ControlRequest:
    """Switch the daemon to ``scheme``."""
    r = control_request(ControlKind.SET_SCHEME)
    r.scheme = int(SchemeCode(scheme))
    return r


def set_weights_request(**weights: float) -> ControlRequest:
    """Replace all cost weights: ``tracking, heading, speed, smoothness, rate, learning, safety``
    (each required)."""
    names = [name for name, _ in wire.WeightsWire._fields_]
    missing = [n for n in names if n not in weights]
    unknown = [n for n in weights if n not in names]
    if missing or unknown:
        raise InvalidSampleError("control.weights", f"missing {missing}, unknown {unknown}")
    r = control_request(ControlKind.SET_WEIGHTS)
    for n in names:
        v = float(weights[n])
        if not math.isfinite(v):
            raise InvalidSampleError(f"control.weights.{n}", "is not a finite number")
        setattr(r.weights, n, v)
    return r


def set_reference_request(waypoints: Sequence[Sequence[float]]) -> ControlRequest:
    """Replace the reference path (``(n, 2)`` waypoints, the last one is the goal)."""
    w = np.asarray(waypoints, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] != 2 or not 1 <= len(w) <= MAX_WAYPOINTS:
        raise InvalidSampleError("control.waypoints", f"needs 1 to {MAX_WAYPOINTS} points as (n, 2), got shape {w.shape}")
    for j, v in enumerate(w):
        _coordinates(f"control.waypoints[{j}]", v)
    r = control_request(ControlKind.SET_REFERENCE)
    r.waypoint_count = len(w)
    np.ctypeslib.as_array(r.waypoints)[: len(w)] = w
    return r


def set_deadline_request(ms: Optional[float]) -> ControlRequest:
    """Set the daemon's replan deadline to ``ms`` milliseconds (0.1 to 60000; the daemon refuses
    others), or back to its default (half the step T0) with ``None``."""
    r = control_request(ControlKind.SET_DEADLINE)
    if ms is not None:
        if not math.isfinite(ms) or not 0.1 <= ms <= 60000.0:
            raise InvalidSampleError("control.deadline_us", f"{ms} ms is outside 0.1 to 60000 ms")
        r.deadline_us = int(ms * 1000.0)
    return r


def set_sensor_request(index: int, position: Sequence[float], power_w: float) -> ControlRequest:
    """Move sensor ``index`` to ``position`` and set its transmit power (watts)."""
    if not 0 <= index < MAX_SENSORS:
        raise InvalidSampleError("control.sensor_index", f"{index} is outside 0..{MAX_SENSORS - 1}")
    _coordinates("control.sensor_position", position)
    if not math.isfinite(power_w) or power_w <= 0:
        raise InvalidSampleError("control.sensor_power_w", f"{power_w} is not a positive finite number")
    r = control_request(ControlKind.SET_SENSOR)
    r.sensor_index = index
    r.sensor_position[:] = [float(position[0]), float(position[1])]
    r.sensor_power_w = float(power_w)
    return r
