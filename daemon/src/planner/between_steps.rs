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

/// How much more clearance at the interval's two steps would lift a pair the check refuses
/// above `target`: the shortfall of its minimum over 64 sub-samples, plus twice the resolution;
/// `None` when the check certifies the pair.
pub fn shortfall(robot: &Robot, iv: &Interval, track: &ObstacleTrack, f_ends: (f64, f64), target: f64) -> Option<f64> {
    if lower_bound(robot, iv, track, f_ends, target) >= target {
        return None;
    }
    let lowest = (0..=64).map(|k| value_at(robot, iv, track, iv.dt * k as f64 / 64.0)).fold(f64::INFINITY, f64::min);
    Some((target - lowest).max(0.0) + 2.0 * RESOLUTION)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::{ConvexPolygon2, Vec2};
    use crate::model::motion::ObstacleMotion;
    use crate::scenario::Scenario;

    struct Lcg(u64);
    impl Lcg {
        /// Uniform in [-1, 1).
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// A random interval (speed up to 1 m/s, turn up to 1.5 rad/s, 0.2 s) next to a random box
    /// or triangle that moves (up to 2 m/s, 1 rad/s, growth up to 0.3 m/s) or stands still.
    fn case(rng: &mut Lcg, robot: &Robot) -> (Interval, ObstacleTrack) {
        let start = [rng.next(), rng.next(), std::f64::consts::PI * rng.next()];
        let control = [rng.next(), 1.5 * rng.next()];
        let dt = 0.2;
        let end = robot.kinematics.step(start, control, dt);
        let dir = std::f64::consts::PI * rng.next();
        let c = Vec2::new(start[0], start[1]) + (0.9 + 0.4 * rng.next()) * Vec2::new(dir.cos(), dir.sin());
        let shape = if rng.next() < 0.0 {
            ConvexPolygon2::rectangle(c, Vec2::new(0.6 + 0.3 * rng.next(), 0.4 + 0.2 * rng.next()), rng.next()).unwrap()
        } else {
            let a = std::f64::consts::PI * rng.next();
            let corner = |b: f64| c + 0.35 * Vec2::new(b.cos(), b.sin());
            ConvexPolygon2::new(&[corner(a), corner(a + 2.1), corner(a + 4.2)]).unwrap()
        };
        let moving = rng.next() < 0.5;
        let motion = if moving {
            ObstacleMotion {
                velocity: 1.4 * Vec2::new(rng.next(), rng.next()),
                yaw_rate: rng.next(),
                growth: 0.15 * (rng.next() + 1.0),
            }
        } else {
            ObstacleMotion::STATIC
        };
        let t0 = 0.2 * (3.0 * (rng.next() + 1.0)).floor();
        let track = ObstacleTrack::new(&shape, motion, 0.05, dt, 10);
        (Interval { start, end, control, t0, dt }, track)
    }

    /// `f` at `n + 1` evenly spaced instants of the interval: brute-force sub-sampling.
    fn sampled_min(robot: &Robot, iv: &Interval, track: &ObstacleTrack, n: usize) -> f64 {
        (0..=n).map(|k| value_at(robot, iv, track, iv.dt * k as f64 / n as f64)).fold(f64::INFINITY, f64::min)
    }

    fn ends(robot: &Robot, iv: &Interval, track: &ObstacleTrack) -> (f64, f64) {
        (value_at(robot, iv, track, 0.0), value_at(robot, iv, track, iv.dt))
    }

    #[test]
    fn never_certifies_what_sub_sampling_finds_closer_and_refuses_only_within_the_resolution() {
        let robot = Scenario::load("factory").expect("built-in").mission.robot;
        let mut rng = Lcg(5);
        let (mut certified, mut refused) = (0, 0);
        for _ in 0..400 {
            let (iv, track) = case(&mut rng, &robot);
            let truth = sampled_min(&robot, &iv, &track, 2000);
            let f = ends(&robot, &iv, &track);
            // Targets around the true minimum, where the answer is hard.
            for offset in [-0.02, -0.002, -0.0005, 0.0, 0.0005, 0.002, 0.02] {
                let target = truth + offset;
                if f.0.min(f.1) < target {
                    continue;
                }
                let lb = lower_bound(&robot, &iv, &track, f, target);
                if lb >= target {
                    certified += 1;
                    assert!(truth >= target - 1e-12, "certified {target} but sub-sampling finds {truth}");
                } else {
                    refused += 1;
                    // Refused only within the resolution (plus what 2000 samples may miss).
                    assert!(target > truth - RESOLUTION - 1e-4, "refused {target}, true min {truth}");
                }
            }
        }
        assert!(certified > 300 && refused > 300, "both answers exercised: {certified} / {refused}");
    }

    /// The extra margin: sub-sampled minimum minus the largest target the check certifies
    /// (found by bisection on the target). Printed for docs/moving-obstacles.md.
    #[test]
    fn conservatism_is_below_the_resolution() {
        let robot = Scenario::load("factory").expect("built-in").mission.robot;
        let mut rng = Lcg(17);
        let mut extras = Vec::new();
        for _ in 0..300 {
            let (iv, track) = case(&mut rng, &robot);
            let truth = sampled_min(&robot, &iv, &track, 2000);
            let f = ends(&robot, &iv, &track);
            let (mut lo, mut hi) = (truth - 0.05, f.0.min(f.1));
            for _ in 0..30 {
                let mid = 0.5 * (lo + hi);
                if lower_bound(&robot, &iv, &track, f, mid) >= mid {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            extras.push(truth - lo);
        }
        let mean = extras.iter().sum::<f64>() / extras.len() as f64;
        let worst = extras.iter().copied().fold(f64::MIN, f64::max);
        println!("between-step check, 300 random intervals: extra margin mean {mean:.2e} m, worst {worst:.2e} m");
        assert!(worst <= RESOLUTION + 1e-6, "worst extra margin {worst}");
        assert!(extras.iter().all(|e| *e >= -1e-9), "never above the truth");
    }

    #[test]
    fn a_corner_passing_between_two_poses_is_caught() {
        // A robot standing still; a triangle's tip sweeps past its side within one step: at both
        // ends it is 0.3 m beyond the footprint, in between 0.05 m from its side.
        let robot = Scenario::load("factory").expect("built-in").mission.robot;
        let fp = &robot.footprint;
        let (x_lo, x_hi) = fp.vertices().iter().fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v.x), b.max(v.x)));
        let half_width = fp.vertices().iter().map(|v| v.y).fold(f64::MIN, f64::max);
        let (start, control, dt) = ([0.0, 0.0, 0.0], [0.0, 0.0], 0.2);
        let tip = Vec2::new(x_hi + 0.3, half_width + 0.05);
        let tri = ConvexPolygon2::new(&[tip, tip + Vec2::new(0.05, 0.6), tip + Vec2::new(0.15, 0.6)]).unwrap();
        let speed = (x_hi - x_lo + 0.6) / dt;
        let m = ObstacleMotion { velocity: Vec2::new(-speed, 0.0), ..ObstacleMotion::STATIC };
        let track = ObstacleTrack::new(&tri, m, 0.0, dt, 1);
        let iv = Interval { start, end: start, control, t0: 0.0, dt };
        let f = ends(&robot, &iv, &track);
        assert!(f.0 > 0.1 && f.1 > 0.1, "both ends keep d_min: {f:?}");
        assert!(lower_bound(&robot, &iv, &track, f, 0.1) < 0.1);
        assert!(sampled_min(&robot, &iv, &track, 1000) < 0.06);
    }
}
