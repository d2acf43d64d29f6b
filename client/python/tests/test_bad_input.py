"""Bad input is refused with the named reason: before sending (the client's own checks) and by
the daemon (a BAD_INPUT or STALE_INPUT plan whose reason names the field)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from cldnav_client import Client, InvalidSampleError, NoServerError, PlanRefusedError, PlanStatus
from cldnav_client import set_scheme_request, set_weights_request

from conftest import unique_prefix, wait_for_answer

SQUARE = np.array([[3.0, 3.0], [4.0, 3.0], [4.0, 4.0], [3.0, 4.0]])


@pytest.mark.parametrize(
    "pose, control, field",
    [
        ((float("nan"), 5.0, 0.0), (0.0, 0.0), "state.pose"),
        ((1.0, 5.0, 0.0), (float("inf"), 0.0), "state.control"),
        ((2e6, 5.0, 0.0), (0.0, 0.0), "state.pose"),
        ((1.0, 5.0), (0.0, 0.0), "state.pose"),
    ],
)
def test_client_refuses_bad_states_naming_the_field(client, pose, control, field):
    with pytest.raises(InvalidSampleError) as e:
        client.publish_state(pose, control)
    assert e.value.field == field


def test_client_refuses_obstacles_over_capacity_naming_the_field(client):
    with pytest.raises(InvalidSampleError, match="65 obstacles exceed the capacity of 64") as e:
        client.publish_obstacles([SQUARE] * 65)
    assert e.value.field == "obstacles"
    circle = [(np.cos(a), np.sin(a)) for a in np.linspace(0, 2 * np.pi, 17, endpoint=False)]
    with pytest.raises(InvalidSampleError, match="17 vertices, over the capacity of 16") as e:
        client.publish_obstacles([SQUARE, circle])
    assert e.value.field == "obstacles[1]"
    with pytest.raises(InvalidSampleError) as e:
        client.publish_obstacles([SQUARE, [(0, 0), (1, float("nan")), (0, 1)]])
    assert e.value.field == "obstacles[1].vertices[1]"
    with pytest.raises(InvalidSampleError) as e:
        set_weights_request(tracking=1.0)
    assert e.value.field == "control.weights"


def test_daemon_refuses_a_non_finite_state_naming_the_field(client):
    client.publish_obstacles([SQUARE])
    seq = client.publish_state((float("nan"), 5.0, 0.0), (0.0, 0.0), validate=False)
    plan = wait_for_answer(client, seq)
    assert plan.status == PlanStatus.BAD_INPUT and plan.horizon == 0
    assert "state.pose is not a finite number" in plan.reason
    with pytest.raises(PlanRefusedError, match="state.pose") as e:
        plan.check()
    assert e.value.status == PlanStatus.BAD_INPUT
    # The daemon goes on serving good input.
    assert wait_for_answer(client, client.publish_state((1.0, 5.0, 0.0))).status in (PlanStatus.OK, PlanStatus.DEGRADED)


def test_daemon_refuses_a_non_convex_polygon_naming_the_obstacle(client):
    dart = [(0.0, 0.0), (2.0, 0.0), (1.0, 0.5), (2.0, 2.0), (0.0, 2.0)]
    client.publish_obstacles([SQUARE, dart])
    seq = client.publish_state((1.0, 5.0, 0.0))
    # The refusal is a plan of its own (answering the last state) or the answer to this state,
    # depending on the daemon's version: look at every plan up to the answer.
    seen = []
    deadline = time.monotonic() + 5.0
    while not any(p.state_sequence == seq for p in seen) and time.monotonic() < deadline:
        seen += client.received_plans()
        time.sleep(0.005)
    refusals = [p for p in seen if p.status == PlanStatus.BAD_INPUT]
    assert refusals, f"no BAD_INPUT among {[p.status.name for p in seen]}"
    assert "obstacle 1" in refusals[0].reason and "not convex" in refusals[0].reason, refusals[0].reason


def test_daemon_calls_an_old_state_stale(client):
    client.publish_obstacles([SQUARE])
    seq = client.publish_state((1.0, 5.0, 0.0), stamp_ns=time.time_ns() - 5_000_000_000)
    plan = wait_for_answer(client, seq)
    assert plan.status == PlanStatus.STALE_INPUT and plan.reason.endswith(" s old"), plan.reason
    with pytest.raises(PlanRefusedError):
        plan.check()


def test_control_without_a_daemon_says_so():
    with Client.connect(unique_prefix("no-daemon")) as c:
        started = time.monotonic()
        with pytest.raises(NoServerError, match="no daemon is serving control requests"):
            c.control(set_scheme_request(0), timeout=0.2)
        assert time.monotonic() - started < 2.0
        assert c.next_plan(timeout=0.05) is None


@pytest.mark.parametrize(
    "motion, field",
    [
        ((float("nan"), 0.0, 0.0, 0.0), "obstacles[0].motion.vx"),
        ((0.0, float("inf"), 0.0, 0.0), "obstacles[0].motion.vy"),
        ((0.0, 0.0, float("nan"), 0.0), "obstacles[0].motion.yaw_rate"),
        ((0.0, 0.0, 0.0, float("-inf")), "obstacles[0].motion.growth"),
        ((25.0, 25.0, 0.0, 0.0), "obstacles[0].motion.velocity"),
        ((0.0, 0.0, -10.5, 0.0), "obstacles[0].motion.yaw_rate"),
        ((0.0, 0.0, 0.0, -0.1), "obstacles[0].motion.growth"),
        ((1.0, 2.0), "obstacles[0].motion"),
    ],
)
def test_client_refuses_bad_motions_naming_the_field(client, motion, field):
    with pytest.raises(InvalidSampleError) as e:
        client.publish_obstacles([SQUARE], motions=[motion])
    assert e.value.field == field
    with pytest.raises(InvalidSampleError) as e:
        client.publish_obstacles([SQUARE, SQUARE], motions=[(0.0, 0.0, 0.0, 0.0)])
    assert e.value.field == "obstacles.motion"


@pytest.mark.parametrize(
    "motion, field",
    [
        ((float("nan"), 0.0, 0.0, 0.0), "obstacles[0].motion.vx is not a finite number"),
        ((0.0, 0.0, 0.0, -0.1), "obstacles[0].motion.growth"),
        ((0.0, 0.0, 11.0, 0.0), "obstacles[0].motion.yaw_rate"),
        ((30.0, 1.0, 0.0, 0.0), "obstacles[0].motion.velocity"),
    ],
)
def test_daemon_refuses_a_bad_motion_naming_the_field(client, motion, field):
    client.publish_obstacles([SQUARE], motions=[motion], validate=False)
    plan = wait_for_answer(client, client.publish_state((1.0, 5.0, 0.0), (0.0, 0.0)))
    assert plan.status == PlanStatus.BAD_INPUT
    assert field in plan.reason
    # A valid moving obstacle is planned with.
    client.publish_obstacles([SQUARE], motions=[(0.0, 0.5, 0.0, 0.1)])
    assert wait_for_answer(client, client.publish_state((1.0, 5.0, 0.0))).status in (PlanStatus.OK, PlanStatus.DEGRADED)
