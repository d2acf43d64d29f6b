//! Verification against the true shapes, and the braking plan published when a plan fails it.

use super::mission::Robot;
use super::{Plan, Snapshot};
use crate::model::geometry::{separation, ConvexPolygon2, Pose2};
use crate::model::kinematics::{position, Control, State};

/// Exact signed clearance of every state `s_1..s_H` to the nearest of `obstacles` (parry, true
/// footprint, true polygons), metres; `f64::INFINITY` with no obstacles.
pub fn clearances(robot: &Robot, states: &[State], obstacles: &[ConvexPolygon2]) -> Vec<f64> {
    states[1..]
        .iter()
        .map(|s| {
            let pose = Pose2::new(s[0], s[1], s[2]);
            obstacles.iter().map(|o| separation(&robot.footprint, pose, o).distance).fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// The outcome of checking a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Verification {
    /// Exact clearance per step `1..=H`.
    pub clearance: Vec<f64>,
    /// Steps whose clearance is below `d_min`.
    pub failing_steps: Vec<usize>,
}

impl Verification {
    /// Whether every step keeps at least `d_min`.
    pub fn passed(&self) -> bool {
        self.failing_steps.is_empty()
    }

    /// The smallest clearance over the horizon.
    pub fn min_clearance(&self) -> f64 {
        self.clearance.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// Checks every step of `states` against every obstacle: clearance `>= d_min`.
pub fn verify(robot: &Robot, states: &[State], obstacles: &[ConvexPolygon2], d_min: f64) -> Verification {
    let clearance = clearances(robot, states, obstacles);
    let failing_steps = clearance.iter().enumerate().filter(|(_, c)| **c < d_min).map(|(h, _)| h + 1).collect();
    Verification { clearance, failing_steps }
}

/// Controls that brake as hard as the rate limits allow, from the applied control to a stop
/// (speed to `max(v_min, 0)`, turn to 0 where the box allows).
pub(crate) fn braking_controls(robot: &Robot, u_prev: Control, horizon: usize, dt: f64) -> Vec<Control> {
    let lim = &robot.limits;
    let target = [lim.min[0].max(0.0), 0.0f64.clamp(lim.min[1], lim.max[1])];
    let mut u = u_prev;
    (0..horizon)
        .map(|_| {
            for i in 0..2 {
                let step = lim.rate[i] * dt;
                let change = target[i] - u[i];
                u[i] = if change.abs() <= step * (1.0 + 1e-9) { target[i] } else { u[i] + step.copysign(change) };
                u[i] = u[i].clamp(lim.min[i], lim.max[i]);
            }
            u
        })
        .collect()
}

/// The plan published when no verified plan exists: [`braking_controls`] from the applied
/// control over the horizon, its exact rollout, clearance to the snapshot's obstacles and rates.
pub(crate) fn braking_plan(snap: &Snapshot<'_>) -> Plan {
    let m = snap.mission;
    let (horizon, dt) = (m.settings.horizon, m.settings.step_s);
    let controls = braking_controls(&m.robot, snap.state.control, horizon, dt);
    let states: Vec<State> = m.robot.kinematics.rollout(snap.state.pose, &controls, dt);
    let clearance = clearances(&m.robot, &states, snap.obstacles);
    let rates = m.sensors.iter().map(|s| states[1..].iter().map(|x| s.rate(position(x), &m.link)).collect()).collect();
    Plan { states, controls, clearance, rates }
}
