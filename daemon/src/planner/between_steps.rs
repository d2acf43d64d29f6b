//! Verification between the steps: the robot's footprint swept from one plan pose to the next
//! (the exact arc of the held control) against each obstacle's own motion over the same
//! interval, with the required clearance as the target distance.
//!
//! The check is a conservative bound, not a sampling. Over one interval let
//! `f(t) = signed distance(footprint at the robot's pose at t, obstacle at t) - margin(t)`.
//! No point of the footprint moves faster than `|v| + |omega| r_robot` (`v`, `omega` the
//! robot's held speed and turn rate, `r_robot` the footprint's radius about the body origin),
//! no point of the obstacle faster than `|v_o| + |yaw_rate| r_o` (about its vertex centroid), and
//! the margin grows at `growth`; the signed distance of two convex shapes changes by at most
//! how far their points move, so `f` is Lipschitz with `L` the sum of the three. On `[a, b]`
//! with the values `f(a)`, `f(b)`, `min f >= (f(a) + f(b) - L (b - a)) / 2`. An interval whose
//! bound reaches the target is certified; one whose end values miss it fails (a witness);
//! otherwise it is halved, down to pieces with `L (b - a) / 2 <= RESOLUTION`. A piece still
//! uncertified at that size fails.
//!
//! Hence: the check never certifies an interval on which some `f(t)` is below the target (the
//! bound is a bound), and it refuses only intervals on which it evaluated some `f(t)` below the
//! target plus [`RESOLUTION`] (a refused leaf has `min(f(a), f(b)) <= bound + L (b - a) / 2`):
//! it is at most [`RESOLUTION`] conservative. The measured figures are in docs/moving-obstacles.md.

use super::mission::Robot;
use crate::model::geometry::{separation, Pose2};
use crate::model::kinematics::{Control, State};
use crate::model::motion::ObstacleTrack;

/// How much more clearance than the target the check may ask before it certifies, metres.
pub const RESOLUTION: f64 = 1e-3;

/// Most evaluations of `f` spent on one (interval, obstacle) pair; past it the pair fails
/// (conservative). Reaching the resolution costs `L T0 / (2 RESOLUTION)` evaluations at most on
/// a pair whose whole interval is within the resolution of the target: 200 at `L = 2 m/s`,
/// `T0 = 0.2 s`.
const BUDGET: usize = 4096;

/// One interval of a plan: from `start` at `t0` (seconds after the plan's step 0) holding
/// `control` for `dt` seconds.
#[derive(Debug, Clone, Copy)]
pub struct Interval {
    /// The pose at the interval's start.
    pub start: State,
    /// The pose at its end (the exact step of `control` from `start`).
    pub end: State,
    /// The control held.
    pub control: Control,
    /// Start time, seconds after step 0.
    pub t0: f64,
    /// Length, seconds.
    pub dt: f64,
}

/// A lower bound of `f` over the interval against `track`, refined until it reaches `target` or
/// shows it cannot (see the module documentation). `f_start` and `f_end` are `f` at the
/// interval's ends (the pose checks compute them). Certified iff the result is `>= target`.
pub fn lower_bound(robot: &Robot, iv: &Interval, track: &ObstacleTrack, f_ends: (f64, f64), target: f64) -> f64 {
    let lipschitz = lipschitz(robot, iv, track);
    let f = |tau: f64| value_at(robot, iv, track, tau);
    bound_by_bisection(&f, lipschitz, iv.dt, f_ends, target, RESOLUTION)
}

/// `f` at `tau` seconds into the interval.
pub fn value_at(robot: &Robot, iv: &Interval, track: &ObstacleTrack, tau: f64) -> f64 {
    let s = robot.kinematics.step(iv.start, iv.control, tau);
    let t = iv.t0 + tau;
    separation(&robot.footprint, Pose2::new(s[0], s[1], s[2]), &track.at_time(t)).distance - track.margin_at_time(t)
}

/// The Lipschitz constant of `f` over the interval: robot, obstacle and margin.
fn lipschitz(robot: &Robot, iv: &Interval, track: &ObstacleTrack) -> f64 {
    let omega = if iv.dt > 0.0 { (iv.end[2] - iv.start[2]) / iv.dt } else { 0.0 };
    let robot_speed = iv.control[0].abs() + omega.abs() * robot.radius();
    robot_speed + track.point_speed() + track.motion().growth
}

/// Branch and bound on `[0, length]`: the smallest piece bound, stopping at the first piece
/// that shows the target missed (its bound is returned, below the target).
fn bound_by_bisection(
    f: &dyn Fn(f64) -> f64,
    lipschitz: f64,
    length: f64,
    (f0, f1): (f64, f64),
    target: f64,
    resolution: f64,
) -> f64 {
    if !(f0.is_finite() && f1.is_finite() && lipschitz.is_finite()) {
        return f0.min(f1).min(target - resolution).min(f64::MAX);
    }
    let mut pieces = vec![(0.0, length, f0, f1)];
    let mut lowest = f64::INFINITY;
    let mut spent = 0;
    while let Some((a, b, fa, fb)) = pieces.pop() {
        let bound = (0.5 * (fa + fb - lipschitz * (b - a))).min(fa.min(fb));
        if bound >= target {
            lowest = lowest.min(bound);
            continue;
        }
        if fa.min(fb) < target || 0.5 * lipschitz * (b - a) <= resolution || spent >= BUDGET {
            return bound;
        }
        let mid = 0.5 * (a + b);
        let fm = f(mid);
        spent += 1;
        if !fm.is_finite() {
            return bound;
        }
        pieces.push((mid, b, fm, fb));
        pieces.push((a, mid, fa, fm));
    }
    lowest
}
