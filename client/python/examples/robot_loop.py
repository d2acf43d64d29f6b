#!/usr/bin/env python3
"""A whole mission against the cldnav daemon from Python: the twin of the Rust robot_loop.

Run a daemon first (``cargo run --release -- daemon --scenario factory``), then
``python client/python/examples/robot_loop.py [--prefix cldnav] [--scenario FILE]``.

The robot is simulated with the exact unicycle model (the zero-order-hold arc the planner
uses) for T0 per plan. Each step: publish the state, wait for the plan that answers it, check
the plan against the obstacles with our own geometry (separating axes on the footprint at each
planned pose), apply its first control. It prints progress and, last, whether the goal was
reached; the exit code is 0 only then. Replace ``drive`` with your robot's interface.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time
import tomllib

import numpy as np

from cldnav_client import Client, PlanStatus
from cldnav_client.geometry import clearance, convex_overlap, footprint_at, unicycle_step

FACTORY = pathlib.Path(__file__).resolve().parents[3] / "daemon" / "scenarios" / "factory.toml"


def load(path: pathlib.Path) -> dict:
    """The parts of a scenario file a robot knows: footprint, step, start, goal, obstacles."""
    with open(path, "rb") as f:
        s = tomllib.load(f)
    return {
        "footprint": np.array(s["robot"]["footprint"], dtype=float),
        "step_s": float(s["planner"]["step_s"]),
        "start": np.array(s["mission"]["start"], dtype=float),
        "goal": np.array(s["mission"]["goal"], dtype=float),
        "tolerance": float(s["mission"].get("goal_tolerance", 0.3)),
        "obstacles": [np.array(o["vertices"], dtype=float) for o in s.get("obstacles", [])],
    }


def plan_collisions(plan, footprint, obstacles) -> list[int]:
    """Steps ``1..=H`` of the plan whose footprint overlaps an obstacle."""
    bad = []
    for k, pose in enumerate(plan.states[1:], start=1):
        body = footprint_at(footprint, pose)
        if any(convex_overlap(body, o) for o in obstacles):
            bad.append(k)
    return bad


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prefix", default="cldnav", help="the daemon's service prefix")
    ap.add_argument("--scenario", type=pathlib.Path, default=FACTORY, help="scenario TOML (default: factory)")
    ap.add_argument("--max-steps", type=int, default=600)
    ap.add_argument("--every", type=int, default=10, help="print progress every N steps")
    args = ap.parse_args()

    sc = load(args.scenario)
    footprint, obstacles, dt = sc["footprint"], sc["obstacles"], sc["step_s"]
    client = Client.connect(args.prefix)
    client.publish_obstacles(obstacles)  # perception: convex polygons, world frame
    pose = sc["start"].copy()
    control = np.zeros(2)
    started = time.monotonic()
    solve_ms, checked, flagged, min_gap, misses = [], 0, 0, math.inf, 0
    reached = False
    step = 0
    for step in range(args.max_steps):
        if np.linalg.norm(pose[:2] - sc["goal"]) <= sc["tolerance"]:
            reached = True
            break
        sequence = client.publish_state(pose, control)
        plan = client.next_plan(timeout=1.0)
        while plan is not None and plan.state_sequence != sequence:
            plan = client.next_plan(timeout=1.0)  # an older plan; the answer follows
        if plan is None:
            misses += 1
            print(f"step {step}: no plan within 1 s; stopping the robot", file=sys.stderr)
            control = np.zeros(2)
        elif plan.status == PlanStatus.IN_COLLISION:
            # The footprint touches or overlaps an obstacle: stop and hand over (a supervised
            # recovery behaviour could follow the attached recovery plan instead).
            print(f"step {step}: the robot at {pose.round(3)} overlaps an obstacle ({plan.reason}); stopped", file=sys.stderr)
            return 1
        elif not plan.followable:
            print(f"step {step}: {plan.status.name}: {plan.reason}", file=sys.stderr)
            control = np.zeros(2)
        else:
            solve_ms.append(plan.solve_us / 1000.0)
            bad = plan_collisions(plan, footprint, obstacles)
            checked += 1
            if bad:
                flagged += 1
                print(f"step {step}: plan {plan.sequence} ({plan.status.name}) overlaps an obstacle at steps {bad}; braking", file=sys.stderr)
                control = np.zeros(2)
            else:
                control = plan.controls[0].copy()  # Ok, Degraded, or a braking plan
        pose = drive(pose, control, dt)
        gap = clearance(footprint, pose, obstacles)
        min_gap = min(min_gap, gap)
        if gap == 0.0:
            print(f"step {step}: the robot touches an obstacle at {pose.round(3)}", file=sys.stderr)
            break
        if step % args.every == 0:
            status = plan.status.name if plan is not None else "none"
            print(
                f"step {step:4d}: pose ({pose[0]:6.2f}, {pose[1]:5.2f}, {pose[2]:+5.2f}) "
                f"v {control[0]:4.2f} m/s, {np.linalg.norm(pose[:2] - sc['goal']):5.2f} m to go, "
                f"plan {status} solve {solve_ms[-1] if solve_ms else float('nan'):.1f} ms, clearance {gap:.2f} m",
                flush=True,
            )
    client.close()
    wall = time.monotonic() - started
    p50 = float(np.median(solve_ms)) if solve_ms else float("nan")
    summary = (
        f"{step} steps ({step * dt:.1f} s simulated, {wall:.1f} s wall), {checked} plans checked collision-free by "
        f"separating axes, {flagged} flagged, {misses} missed, closest approach {min_gap:.3f} m, solve p50 {p50:.1f} ms"
    )
    if reached:
        print(f"goal reached: {summary}")
        return 0
    print(f"goal NOT reached (at {pose[:2].round(2)}, {np.linalg.norm(pose[:2] - sc['goal']):.2f} m away): {summary}")
    return 1


def drive(pose: np.ndarray, control: np.ndarray, dt: float) -> np.ndarray:
    """Stand-in for the robot: the exact unicycle arc for one step."""
    return unicycle_step(pose, control, dt)


if __name__ == "__main__":
    sys.exit(main())
