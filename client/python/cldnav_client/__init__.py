"""cldnav_client: talk to the cldnav planner daemon from Python over iceoryx2 shared memory.

    from cldnav_client import Client
    client = Client.connect("cldnav")
    client.publish_obstacles([[(3.4, 4.7), (4.6, 4.7), (4.6, 5.7), (3.4, 5.7)]])
    seq = client.publish_state((1.0, 5.0, 0.0), (0.0, 0.0))
    plan = client.next_plan(timeout=0.5)
    if plan is not None and plan.state_sequence == seq:
        v, psi = plan.check().controls[0]
"""

from .client import (
    CldnavError,
    Client,
    ConnectError,
    RobotConnectedError,
    ControlResult,
    ControlTimeoutError,
    InvalidSampleError,
    NoServerError,
    Plan,
    PlanRefusedError,
    ProtocolError,
    TransportError,
    control_request,
    set_reference_request,
    set_scheme_request,
    set_deadline_request,
    set_sensor_request,
    set_weights_request,
    validate_motions,
    validate_obstacles,
    validate_state,
)
from .wire import ControlKind, PlanStatus, Progress, SchemeCode

__all__ = [
    "CldnavError",
    "Client",
    "ConnectError",
    "RobotConnectedError",
    "ControlKind",
    "ControlResult",
    "ControlTimeoutError",
    "InvalidSampleError",
    "NoServerError",
    "Plan",
    "PlanRefusedError",
    "PlanStatus",
    "Progress",
    "ProtocolError",
    "SchemeCode",
    "TransportError",
    "control_request",
    "set_reference_request",
    "set_scheme_request",
    "set_deadline_request",
    "set_sensor_request",
    "set_weights_request",
    "validate_motions",
    "validate_obstacles",
    "validate_state",
]
