"""ctypes mirrors of cldnav's wire types (the Rust ``#[repr(C)]`` structs of the schema crate).

Each structure carries the iceoryx2 type name of its Rust twin (``type_name()``), so a service
opened from Python matches the one the daemon opened. ``tests/test_layout.py`` checks every
size, alignment, offset, field type, code and service setting here against
``cldnav schema layout --json``: a schema change that forgets this file fails the suite.
"""

from __future__ import annotations

import ctypes
import enum

# Capacities (schema/src/capacity.rs).
MAX_OBSTACLES = 64
MAX_VERTICES = 16
MAX_HORIZON = 64
MAX_SENSORS = 8
MAX_WAYPOINTS = 64
TEXT_LEN = 192
MAX_CLIENTS = 16
MAX_COORDINATE = 1e6
# Bits of PlanSample.deadline (schema/src/plan.rs).
DEADLINE_CUT_SHORT = 1
DEADLINE_OVERRAN = 2
# Obstacle motion ranges (schema/src/motion.rs).
MAX_OBSTACLE_SPEED = 30.0
MAX_OBSTACLE_YAW_RATE = 10.0
MAX_OBSTACLE_GROWTH = 10.0

CAPACITIES = {
    "MAX_OBSTACLES": MAX_OBSTACLES,
    "MAX_VERTICES": MAX_VERTICES,
    "MAX_HORIZON": MAX_HORIZON,
    "MAX_SENSORS": MAX_SENSORS,
    "MAX_WAYPOINTS": MAX_WAYPOINTS,
    "TEXT_LEN": TEXT_LEN,
    "MAX_CLIENTS": MAX_CLIENTS,
    "MAX_COORDINATE": MAX_COORDINATE,
    "DEADLINE_CUT_SHORT": DEADLINE_CUT_SHORT,
    "DEADLINE_OVERRAN": DEADLINE_OVERRAN,
}

# Event ids a client notifies on the wake service after sending (schema/src/services.rs).
WAKE_STATE = 1
WAKE_OBSTACLES = 2
WAKE_CONTROL = 3
WAKE_EVENTS = {"WAKE_STATE": WAKE_STATE, "WAKE_OBSTACLES": WAKE_OBSTACLES, "WAKE_CONTROL": WAKE_CONTROL}

DEFAULT_PREFIX = "cldnav"


class PlanStatus(enum.IntEnum):
    """How a plan ended (``PlanSample.status``)."""

    OK = 0
    """Converged and verified."""
    DEGRADED = 1
    """Verified, but the MM loop stopped before converging."""
    INFEASIBLE = 2
    """No convex program could be solved; a braking plan is attached."""
    UNSAFE = 3
    """The plan failed verification; a braking plan is attached."""
    STALE_INPUT = 4
    """The newest state was too old; no plan is attached."""
    BAD_INPUT = 5
    """The input was refused; ``reason`` says why; no plan is attached."""
    IN_COLLISION = 6
    """The robot already overlaps an obstacle; a recovery plan is attached (back out or
    brake): report it as a fault, do not drive on as if all were well."""
    STALLED = 7
    """No progress towards the goal over the planner's stall window and nothing to wait for:
    ``reason`` names the cause; the plan attached is the one the planner still recommends.
    Report it and intervene."""
    ESCAPE = 8
    """The plan failed verification and braking is predicted to be struck by a moving obstacle:
    the plan attached is the escape that keeps the most predicted clearance; ``reason`` names the
    mover and the escape, or says that no candidate is safe. Follow it: standing still is the
    predicted contact."""


class Progress(enum.IntEnum):
    """Whether the robot is getting anywhere (``PlanSample.progress``)."""

    UNKNOWN = 0
    """Not judged yet (the stall window is not covered) or not at all (refused input)."""
    ADVANCING = 1
    """Progress towards the goal over the window."""
    WAITING = 2
    """Stopped while a moving obstacle is near: waiting for it, not stalled."""
    STALLED = 3
    """Stopped short of the goal with nothing to wait for."""
    AT_GOAL = 4
    """Within the goal tolerance."""


class ControlKind(enum.IntEnum):
    """What a control request changes (``ControlRequest.kind``)."""

    SET_WEIGHTS = 1
    SET_SCHEME = 2
    SET_REFERENCE = 3
    SET_SENSOR = 4
    SET_DEADLINE = 5


class SchemeCode(enum.IntEnum):
    """A navigation scheme (``ControlRequest.scheme``)."""

    PMM_COMMU = 0
    OBCA = 1
    RDA = 2
    RDA_COMMU = 3
    CLD = 4


class _Wire(ctypes.Structure):
    """A wire structure: its iceoryx2 type name is ``cldnav::<Name>/1``."""

    _type_name = ""

    @classmethod
    def type_name(cls) -> str:
        """The iceoryx2 type name, equal to the Rust ``#[type_name]``."""
        return cls._type_name


u8, u32, u64, f64 = ctypes.c_uint8, ctypes.c_uint32, ctypes.c_uint64, ctypes.c_double


class StateSample(_Wire):
    """The robot's measured state (robot to daemon)."""

    _type_name = "cldnav::StateSample/1"
    _fields_ = [
        ("epoch", u64),
        ("sequence", u64),
        ("stamp_ns", u64),
        ("pose", f64 * 3),
        ("control", f64 * 2),
    ]


class MotionWire(_Wire):
    """How one obstacle moves at its sample's stamp: velocity of its vertex centroid (m/s),
    yaw rate about it (rad/s), uncertainty growth (m of clearance per s of look-ahead)."""

    _type_name = "cldnav::MotionWire/1"
    _fields_ = [
        ("vx", f64),
        ("vy", f64),
        ("yaw_rate", f64),
        ("growth", f64),
    ]


class PolygonWire(_Wire):
    """One convex polygon and its motion."""

    _type_name = "cldnav::PolygonWire/2"
    _fields_ = [
        ("vertex_count", u32),
        ("reserved", u32),
        ("vertices", (f64 * 2) * MAX_VERTICES),
        ("motion", MotionWire),
    ]


class ObstacleSample(_Wire):
    """The current obstacles (perception to daemon)."""

    _type_name = "cldnav::ObstacleSample/2"
    _fields_ = [
        ("epoch", u64),
        ("sequence", u64),
        ("stamp_ns", u64),
        ("count", u32),
        ("reserved", u32),
        ("polygons", PolygonWire * MAX_OBSTACLES),
    ]


class ObjectiveWire(_Wire):
    """The objective's terms at the plan."""

    _type_name = "cldnav::ObjectiveWire/1"
    _fields_ = [(name, f64) for name in ("c0", "c1", "c2", "c3", "speed", "smoothness", "total")]


class PlanSample(_Wire):
    """One plan (daemon to robot)."""

    _type_name = "cldnav::PlanSample/1"
    _fields_ = [
        ("epoch", u64),
        ("sequence", u64),
        ("state_epoch", u64),
        ("state_sequence", u64),
        ("stamp_ns", u64),
        ("received_ns", u64),
        ("config_version", u64),
        ("solve_us", u64),
        ("status", u8),
        ("progress", u8),
        ("deadline", u8),
        ("reserved", u8 * 1),
        ("mm_iterations", u32),
        ("horizon", u32),
        ("sensors", u32),
        ("reason_len", u32),
        ("reason", u8 * TEXT_LEN),
        ("objective", ObjectiveWire),
        ("states", (f64 * 3) * (MAX_HORIZON + 1)),
        ("controls", (f64 * 2) * MAX_HORIZON),
        ("clearance", f64 * MAX_HORIZON),
        ("rates", (f64 * MAX_HORIZON) * MAX_SENSORS),
    ]


class WeightsWire(_Wire):
    """The cost weights."""

    _type_name = "cldnav::WeightsWire/1"
    _fields_ = [
        (name, f64) for name in ("tracking", "heading", "speed", "smoothness", "rate", "learning", "safety")
    ]


class ControlRequest(_Wire):
    """A control request (weights, scheme, reference path or a sensor)."""

    _type_name = "cldnav::ControlRequest/1"
    _fields_ = [
        ("kind", u8),
        ("scheme", u8),
        ("reserved", u8 * 2),
        ("waypoint_count", u32),
        ("sensor_index", u32),
        ("deadline_us", u32),
        ("sensor_position", f64 * 2),
        ("sensor_power_w", f64),
        ("weights", WeightsWire),
        ("waypoints", (f64 * 2) * MAX_WAYPOINTS),
    ]


class ControlResponse(_Wire):
    """The answer to a control request."""

    _type_name = "cldnav::ControlResponse/1"
    _fields_ = [
        ("accepted", u8),
        ("reserved", u8 * 3),
        ("message_len", u32),
        ("config_version", u64),
        ("message", u8 * TEXT_LEN),
    ]


WIRE_TYPES = [
    StateSample,
    MotionWire,
    PolygonWire,
    ObstacleSample,
    ObjectiveWire,
    PlanSample,
    WeightsWire,
    ControlRequest,
    ControlResponse,
]

# Every service's settings, exactly as the daemon opens them (schema/src/services.rs, as
# iceoryx2 records them: `cldnav schema layout --json`). Processes that open one service must
# agree on all of them.
SERVICES = {
    "state": {
        "pattern": "publish_subscribe",
        "payloads": ["StateSample"],
        "settings": {
            "history_size": 1,
            "max_nodes": 20,
            "max_publishers": MAX_CLIENTS,
            "max_subscribers": MAX_CLIENTS,
            "safe_overflow": 1,
            "subscriber_max_borrowed_samples": 2,
            "subscriber_max_buffer_size": 8,
        },
    },
    "obstacles": {
        "pattern": "publish_subscribe",
        "payloads": ["ObstacleSample"],
        "settings": {
            "history_size": 1,
            "max_nodes": 20,
            "max_publishers": MAX_CLIENTS,
            "max_subscribers": MAX_CLIENTS,
            "safe_overflow": 1,
            "subscriber_max_borrowed_samples": 2,
            "subscriber_max_buffer_size": 4,
        },
    },
    "plan": {
        "pattern": "publish_subscribe",
        "payloads": ["PlanSample"],
        "settings": {
            "history_size": 1,
            "max_nodes": 20,
            "max_publishers": 2,
            "max_subscribers": MAX_CLIENTS,
            "safe_overflow": 1,
            "subscriber_max_borrowed_samples": 2,
            "subscriber_max_buffer_size": 4,
        },
    },
    "control": {
        "pattern": "request_response",
        "payloads": ["ControlRequest", "ControlResponse"],
        "settings": {
            "fire_and_forget_requests": 1,
            "max_active_requests_per_client": 4,
            "max_borrowed_responses_per_pending_response": 2,
            "max_clients": MAX_CLIENTS,
            "max_loaned_requests": 2,
            "max_nodes": 20,
            "max_response_buffer_size": 2,
            "max_servers": 2,
            "safe_overflow_for_requests": 1,
            "safe_overflow_for_responses": 1,
        },
    },
    "wake": {
        "pattern": "event",
        "payloads": [],
        "settings": {"event_id_max_value": 255, "max_listeners": MAX_CLIENTS + 2, "max_nodes": 36, "max_notifiers": MAX_CLIENTS + 2},
    },
    "plan-ready": {
        "pattern": "event",
        "payloads": [],
        "settings": {"event_id_max_value": 255, "max_listeners": MAX_CLIENTS + 2, "max_nodes": 36, "max_notifiers": MAX_CLIENTS + 2},
    },
}


def read_text(buffer: ctypes.Array, length: int) -> str:
    """A wire string (UTF-8, explicit length, clamped to the buffer; lossy on bad UTF-8)."""
    n = max(0, min(int(length), len(buffer)))
    return bytes(buffer[:n]).decode("utf-8", errors="replace")


def write_text(buffer: ctypes.Array, text: str) -> int:
    """Writes ``text`` into a wire string buffer, cut at a character boundary; returns the length."""
    data = text.encode("utf-8")[: len(buffer)]
    while data:
        try:
            data.decode("utf-8")
            break
        except UnicodeDecodeError:
            data = data[:-1]
    ctypes.memmove(buffer, data, len(data))
    return len(data)
