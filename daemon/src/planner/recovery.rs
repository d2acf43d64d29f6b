//! A robot already in collision: the test, and the recovery plan it gets instead of MM.
//!
//! A footprint that touches or overlaps an obstacle at the measured state (pushed, odometry
//! drift, an obstacle that appeared on it) cannot be planned as if all were well: no plan from
//! there keeps `d_min`, and the rule "never closer than now" would call a plan from inside an
//! obstacle verified. The replan skips MM and answers [`PlanStatus::InCollision`] with a recovery
//! plan.
//!
//! The recovery plan backs out the shortest way the robot can move. The shortest way to free
//! space for a free body is along the contact normal, by the penetration depth; this robot moves
//! along its heading, so the candidates are straight drives along it, forward and (when the speed
//! box allows) in reverse, at half the nominal speed with the rate limits from the control
//! applied now, each braking to a stop from the step it is `d_min` clear; and braking where it
//! stands. A candidate is admissible only if, at every step and for every obstacle, it is never
//! closer than `min(d_min, its clearance now)` (it never goes deeper into what it overlaps, and
//! keeps `d_min` from the rest). Of the admissible straight drives the one that is free soonest
//! wins, then the one with the larger final clearance; a drive that does not end clearer than
//! the robot is now is not taken. Braking is the answer when nothing else is admissible: it is
//! the plan that moves least. Every candidate is an exact rollout within the robot's limits, so
//! the robot can follow what it gets.
//!
//! Moving obstacles are taken where they are at the state's time (the test and the recovery
//! plan both): a recovery plan is short and slow, and backing out of a contact is decided by
//! what the robot touches now.
//!
//! [`PlanStatus::InCollision`]: super::PlanStatus::InCollision

use super::mission::Robot;
use super::verify::braking_controls;
use super::{Plan, SeedKind, Snapshot};
use crate::model::geometry::{separation, ConvexPolygon2, Pose2};
use crate::model::kinematics::{Control, State};

/// Clearance at or below which the footprint counts as touching an obstacle, metres: below what
/// a robot's localisation resolves, above the rounding of parry's answers on touching shapes.
pub const CONTACT_TOLERANCE: f64 = 1e-6;

/// Speed of the straight recovery drives, as a fraction of the nominal speed.
const RECOVERY_SPEED_FRACTION: f64 = 0.5;

/// Exact signed clearance of every state `s_1..s_H` to the nearest of `obstacles` (as they are
/// now: recovery plans against the obstacles at the state's time), metres.
fn clearances(robot: &Robot, states: &[State], obstacles: &[ConvexPolygon2]) -> Vec<f64> {
    states[1..].iter().map(|s| obstacles.iter().map(|o| exact(robot, *s, o)).fold(f64::INFINITY, f64::min)).collect()
}

/// The exact clearance of the footprint at `pose` to the nearest obstacle (`f64::INFINITY` with
/// none).
pub(crate) fn clearance_at(robot: &Robot, pose: State, obstacles: &[ConvexPolygon2]) -> f64 {
    clearances(robot, &[pose, pose], obstacles).first().copied().unwrap_or(f64::INFINITY)
}

/// Whether the footprint at `pose` touches or overlaps an obstacle.
pub(crate) fn in_collision(robot: &Robot, pose: State, obstacles: &[ConvexPolygon2]) -> bool {
    clearance_at(robot, pose, obstacles) <= CONTACT_TOLERANCE
}

/// The recovery plan from the snapshot's state (see the module documentation) and the
/// candidate taken: [`SeedKind::RecoveryForward`], [`SeedKind::RecoveryReverse`] or
/// [`SeedKind::RecoveryBrake`].
pub(crate) fn recovery_plan(snap: &Snapshot<'_>) -> (SeedKind, Plan) {
    let m = snap.mission;
    let robot = &m.robot;
    let (horizon, dt, d_min) = (m.settings.horizon, m.settings.step_s, m.settings.d_min);
    let s0 = snap.state.pose;
    let floors: Vec<f64> = snap.obstacles.iter().map(|o| d_min.min(exact(robot, s0, o))).collect();
    let now = floors.iter().copied().fold(f64::INFINITY, f64::min);
    let lim = &robot.limits;
    let speed = RECOVERY_SPEED_FRACTION * robot.nominal_speed.abs();
    let mut directions: Vec<(SeedKind, f64)> = Vec::new();
    if lim.max[0] > 0.0 {
        directions.push((SeedKind::RecoveryForward, speed.min(lim.max[0])));
    }
    if lim.min[0] < 0.0 {
        directions.push((SeedKind::RecoveryReverse, (-speed).max(lim.min[0])));
    }
    // (steps until free, final clearance, name, controls) of the best admissible drive.
    let mut best: Option<(usize, f64, SeedKind, Vec<Control>)> = None;
    for (name, v) in directions {
        if v == 0.0 {
            continue;
        }
        let controls = straight_drive(snap, v, horizon, dt);
        let states = robot.kinematics.rollout(s0, &controls, dt);
        if !admissible(robot, &states, snap.obstacles, &floors) {
            continue;
        }
        let clear = clearances(robot, &states, snap.obstacles);
        let final_clearance = clear.last().copied().unwrap_or(now);
        if final_clearance <= now {
            continue;
        }
        let free_at = clear.iter().position(|c| *c > CONTACT_TOLERANCE).unwrap_or(usize::MAX);
        let better = best.as_ref().is_none_or(|(f, c, _, _)| (free_at, -final_clearance) < (*f, -*c));
        if better {
            best = Some((free_at, final_clearance, name, controls));
        }
    }
    let (name, controls) = match best {
        Some((_, _, name, controls)) => (name, controls),
        None => (SeedKind::RecoveryBrake, braking_controls(robot, snap.state.control, horizon, dt)),
    };
    (name, plan_of(snap, controls))
}

/// Exact signed clearance of the footprint at `s` to one obstacle.
fn exact(robot: &Robot, s: State, o: &ConvexPolygon2) -> f64 {
    separation(&robot.footprint, Pose2::new(s[0], s[1], s[2]), o).distance
}

/// Whether every step of `states` keeps every obstacle at its floor (`min(d_min, clearance
/// now)`), to within rounding.
fn admissible(robot: &Robot, states: &[State], obstacles: &[ConvexPolygon2], floors: &[f64]) -> bool {
    states.iter().skip(1).all(|s| obstacles.iter().zip(floors).all(|(o, floor)| exact(robot, *s, o) >= floor - 1e-9))
}

/// Controls that turn the steering to straight and the speed to `v` as fast as the rate limits
/// allow from the applied control, hold them until the robot is `d_min` clear of every obstacle,
/// and brake from there.
fn straight_drive(snap: &Snapshot<'_>, v: f64, horizon: usize, dt: f64) -> Vec<Control> {
    let m = snap.mission;
    let robot = &m.robot;
    let lim = &robot.limits;
    let target = [v, 0.0f64.clamp(lim.min[1], lim.max[1])];
    let mut u = snap.state.control;
    let mut s = snap.state.pose;
    let mut controls = Vec::with_capacity(horizon);
    while controls.len() < horizon {
        u = lim.step_towards(u, target, dt);
        controls.push(u);
        s = robot.kinematics.step(s, u, dt);
        if clearance_at(robot, s, snap.obstacles) >= m.settings.d_min {
            let rest = horizon - controls.len();
            controls.extend(braking_controls(robot, u, rest, dt));
        }
    }
    controls
}

/// The plan of `controls` from the snapshot's state: exact rollout, clearance, rates.
fn plan_of(snap: &Snapshot<'_>, controls: Vec<Control>) -> Plan {
    let m = snap.mission;
    let states: Vec<State> = m.robot.kinematics.rollout(snap.state.pose, &controls, m.settings.step_s);
    let clearance = clearances(&m.robot, &states, snap.obstacles);
    let rates = m.rates_along(&states);
    Plan { states, controls, clearance, rates }
}
