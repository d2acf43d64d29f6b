"""Every message type through a running daemon: state and obstacles in, plans out, control
requests and responses both ways."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from cldnav_client import Client, ControlKind, InvalidSampleError, RobotConnectedError, PlanStatus, SchemeCode, control_request, set_deadline_request
from cldnav_client import set_reference_request, set_scheme_request, set_sensor_request, set_weights_request
from cldnav_client.geometry import clearance, unicycle_step

from conftest import wait_for_answer

FOOTPRINT = np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]])  # factory's robot
CRATE = np.array([[3.4, 4.7], [4.6, 4.7], [4.6, 5.7], [3.4, 5.7]])
WEDGE = np.array([[2.0, 3.6], [2.8, 3.9], [2.2, 4.2]])


def test_state_and_obstacles_in_plan_out(client):
    client.publish_obstacles([CRATE, WEDGE])
    seq = client.publish_state((1.0, 5.0, 0.0), (0.0, 0.0))
    plan = wait_for_answer(client, seq)
    assert plan.state_epoch == client.epoch
    assert plan.status in (PlanStatus.OK, PlanStatus.DEGRADED), plan.reason
    assert plan.horizon == 20 and plan.states.shape == (21, 3) and plan.controls.shape == (20, 2)
    assert plan.rates.shape == (2, 20) and np.all(plan.rates >= 0)
    np.testing.assert_allclose(plan.states[0], (1.0, 5.0, 0.0), atol=1e-12)
    assert plan.solve_us > 0 and plan.stamp_ns >= plan.received_ns > 0
    assert math.isfinite(plan.objective["total"])
    # The plan is an exact unicycle rollout of its controls.
    for k in range(plan.horizon):
        np.testing.assert_allclose(unicycle_step(plan.states[k], plan.controls[k], 0.2), plan.states[k + 1], atol=1e-9)
    # The obstacles arrived vertex for vertex: the daemon's exact clearances are ours.
    ours = [clearance(FOOTPRINT, s, [CRATE, WEDGE]) for s in plan.states[1:]]
    np.testing.assert_allclose(plan.clearance, ours, atol=1e-6)
    # The next state gets the next plan.
    seq2 = client.publish_state(plan.states[1], plan.controls[0])
    assert seq2 == seq + 1
    nxt = wait_for_answer(client, seq2)
    assert nxt.sequence > plan.sequence and client.latest_plan() is None


def test_control_requests_and_responses(client):
    client.publish_obstacles([CRATE])
    base = wait_for_answer(client, client.publish_state((1.0, 5.0, 0.0))).config_version
    r = client.control(set_scheme_request(SchemeCode.RDA))
    assert r.accepted and r.config_version == base + 1, r.message
    plan = wait_for_answer(client, client.publish_state((1.0, 5.0, 0.0)))
    assert plan.config_version == r.config_version
    r = client.control(
        set_weights_request(tracking=1.0, heading=0.1, speed=0.5, smoothness=0.1, rate=0.2, learning=1.0, safety=1.0)
    )
    assert r.accepted, r.message
    r = client.control(set_reference_request([(1.0, 5.0), (10.0, 5.0), (19.0, 5.0)]))
    assert r.accepted, r.message
    r = client.control(set_sensor_request(0, (7.0, 8.0), 0.02))
    assert r.accepted, r.message
    bad = control_request(ControlKind.SET_SCHEME)
    bad.scheme = 99
    r = client.control(bad)
    assert not r.accepted and r.message, "an unknown scheme is refused with a message"
    r = client.control(set_sensor_request(7, (7.0, 8.0), 0.02))
    assert not r.accepted and "sensor" in r.message


@pytest.mark.parametrize("scheme", list(SchemeCode))
def test_every_scheme_plans(client, scheme):
    client.publish_obstacles([CRATE])
    assert client.control(set_scheme_request(scheme)).accepted
    plan = wait_for_answer(client, client.publish_state((1.0, 5.0, 0.0)))
    assert plan.status in (PlanStatus.OK, PlanStatus.DEGRADED), f"{scheme.name}: {plan.status.name} {plan.reason}"


def test_a_deadline_set_over_the_control_channel_reaches_the_plan(client):
    client.publish_obstacles([CRATE])
    wait_for_answer(client, client.publish_state((1.0, 5.0, 0.0)))
    r = client.control(set_deadline_request(0.1))
    assert r.accepted and "deadline set to 0.1 ms" in r.message, r.message
    plan = wait_for_answer(client, client.publish_state((1.0, 5.0, 0.0)))
    assert plan.deadline_cut_short, (plan.status, plan.reason)
    assert plan.status in (PlanStatus.DEGRADED, PlanStatus.UNSAFE)
    assert plan.reason.startswith("deadline"), plan.reason
    r = client.control(set_deadline_request(None))
    assert r.accepted and "deadline set to 100 ms" in r.message, r.message
    with pytest.raises(InvalidSampleError, match="control.deadline_us"):
        set_deadline_request(0.01)


def test_a_second_robot_on_the_prefix_fails_at_connect(client):
    """One robot per prefix (as the Rust client): a second connect fails loudly, the first one
    keeps being planned."""
    with pytest.raises(RobotConnectedError, match="another robot is connected"):
        Client.connect(client.prefix)
    seq = client.publish_state((1.0, 5.0, 0.0), (0.0, 0.0))
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        plan = client.next_plan(timeout=0.5)
        if plan is not None and plan.state_sequence == seq:
            break
    else:
        pytest.fail("no plan for the first robot's state")
