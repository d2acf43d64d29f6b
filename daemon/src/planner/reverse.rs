//! The reverse manoeuvre: a car whose speed range includes reverse, with its goal inside one of
//! its smallest turning circles (no forward path reaches it, `progress::goal_inside_turning_circle`),
//! backs up with the steering turned away from the goal's side (reversing so turns its nose
//! towards the goal) until the goal has left both circles, then drives forward to the goal.
//!
//! The seed is rolled out with the rate limits from the applied control, at half the nominal
//! speed in reverse (within the speed box), for at most half the horizon; the forward part is
//! the guide's pure pursuit along the straight line from where the reversing ends to the goal.
//! While the goal stays inside a circle the seed is preferred to every other (when it has no
//! safety violation): the others cannot reach the goal from here.

use super::context::Context;
use super::guide::{follow, Follower};
use super::progress::goal_inside_turning_circle;
use super::reference::Polyline;
use crate::model::kinematics::{position, Control};

/// Speed of the reversing part, as a fraction of the nominal speed.
const REVERSE_SPEED_FRACTION: f64 = 0.5;

/// The manoeuvre's controls, or `None` when the robot cannot reverse or the goal is not inside
/// a turning circle.
pub(crate) fn manoeuvre(ctx: &Context<'_>, follower: &Follower) -> Option<Vec<Control>> {
    let m = ctx.snap.mission;
    let lim = &m.robot.limits;
    if lim.min[0] >= 0.0 {
        return None;
    }
    let s0 = ctx.snap.state.pose;
    let (_, side) = goal_inside_turning_circle(m, s0)?;
    let target = [
        (-REVERSE_SPEED_FRACTION * m.robot.nominal_speed.abs()).max(lim.min[0]),
        if side > 0.0 { lim.min[1] } else { lim.max[1] },
    ];
    let (horizon, dt) = (ctx.horizon(), ctx.dt());
    let (mut s, mut u) = (s0, ctx.snap.state.control);
    let mut controls = Vec::with_capacity(horizon);
    while controls.len() < horizon / 2 {
        for i in 0..2 {
            let step = lim.rate[i] * dt;
            u[i] = (u[i] + (target[i] - u[i]).clamp(-step, step)).clamp(lim.min[i], lim.max[i]);
        }
        controls.push(u);
        s = m.robot.kinematics.step(s, u, dt);
        if goal_inside_turning_circle(m, s).is_none() {
            break;
        }
    }
    let forward = Polyline::new(&[position(&s), m.goal()]);
    let rest = horizon - controls.len();
    controls.extend(follow(follower, &forward, s, u, rest));
    Some(controls)
}
