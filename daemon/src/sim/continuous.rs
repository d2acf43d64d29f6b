//! The simulator's continuous collision check: the smallest exact distance between the robot's
//! footprint and one obstacle over a whole step, both moving, to within [`TOLERANCE_M`].
//!
//! This is the ground truth the runs are judged by, so it shares nothing with the planner's
//! verification but the parry distance of two placed polygons ([`separation`]: Euclidean
//! distance when apart, minus the penetration depth when they overlap). Over the step the robot
//! follows the exact arc of the held control and the obstacle its exact scripted motion; the
//! signed distance `f(tau)` between them is Lipschitz in time with constant
//! `K = (|v| + |omega| R) + (|v_o| + |omega_o| r_o)`: no point of the footprint (radius `R` about
//! the body origin) moves faster than the first term, no point of the obstacle (radius `r_o`
//! about its vertex centroid) faster than the second, and the signed distance of two convex
//! sets moves by at most the sum of their largest point displacements. So on an interval
//! `[a, b]` with distances `f(a)`, `f(b)`, no `f(tau)` is below `(f(a) + f(b) - K (b - a)) / 2`.
//! The check bisects every interval whose bound lies more than [`TOLERANCE_M`] below the
//! smallest distance found so far, and stops when none does: the answer is then at most
//! [`TOLERANCE_M`] above the true minimum over the step (never below it: it is a sampled
//! distance). A far obstacle costs the two end points; a close pass about `2 log2(K T0 /
//! TOLERANCE_M)` evaluations.

use crate::model::geometry::{separation, ConvexPolygon2, Pose2};
use crate::model::kinematics::{Control, Kinematics, State};

/// How far above the true minimum over a step the reported minimum may lie, metres (0.1 mm:
/// two orders below the smallest `d_min` of the built-in scenes).
pub const TOLERANCE_M: f64 = 1e-4;

/// Interval evaluations per (step, obstacle) at most: a cap that a finite `K` never reaches
/// (`K T0 / TOLERANCE_M` would have to exceed about 2^40); a bound on the work for any input.
const MAX_EVALUATIONS: usize = 4096;

/// The robot's motion over one step: the state at its start, the held control, the length.
#[derive(Debug, Clone, Copy)]
pub struct RobotSweep<'a> {
    /// The robot's kinematics.
    pub kinematics: Kinematics,
    /// Its footprint, body frame.
    pub footprint: &'a ConvexPolygon2,
    /// The state at the start of the step.
    pub state: State,
    /// The control held over the step.
    pub control: Control,
    /// The step's length, seconds.
    pub dt: f64,
}

impl RobotSweep<'_> {
    /// The pose `tau` seconds into the step (exact arc).
    fn pose(&self, tau: f64) -> Pose2 {
        let s = self.kinematics.step(self.state, self.control, tau);
        Pose2::new(s[0], s[1], s[2])
    }

    /// Upper bound of any footprint point's speed over the step: `|v| + |omega| R`.
    pub fn point_speed_bound(&self) -> f64 {
        // The heading after one second of the held control is `theta + omega` exactly.
        let omega = self.kinematics.step(self.state, self.control, 1.0)[2] - self.state[2];
        let r = self.footprint.radius_about(crate::model::geometry::Vec2::zeros());
        self.control[0].abs() + omega.abs() * r
    }
}

/// The smallest distance over a step and when it happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// Smallest signed distance found, metres (at most [`TOLERANCE_M`] above the true one).
    pub distance: f64,
    /// Seconds into the step at which it was found.
    pub at_s: f64,
}

/// The smallest distance between the robot sweeping `robot` and the obstacle whose shape
/// `tau` seconds into the step is `obstacle(tau)` and whose points move no faster than
/// `obstacle_speed` m/s.
pub fn closest_over_step(
    robot: &RobotSweep<'_>,
    obstacle: impl Fn(f64) -> ConvexPolygon2,
    obstacle_speed: f64,
) -> Closest {
    let f = |tau: f64| separation(robot.footprint, robot.pose(tau), &obstacle(tau)).distance;
    let k = robot.point_speed_bound() + obstacle_speed;
    let (f0, f1) = (f(0.0), f(robot.dt));
    let mut best = if f1 < f0 { Closest { distance: f1, at_s: robot.dt } } else { Closest { distance: f0, at_s: 0.0 } };
    if !(k.is_finite() && robot.dt > 0.0) {
        return best;
    }
    let mut open = vec![(0.0, robot.dt, f0, f1)];
    let mut evaluations = 2;
    while let Some((a, b, fa, fb)) = open.pop() {
        let bound = (fa + fb - k * (b - a)) / 2.0;
        if bound >= best.distance - TOLERANCE_M || evaluations >= MAX_EVALUATIONS {
            continue;
        }
        let m = 0.5 * (a + b);
        let fm = f(m);
        evaluations += 1;
        if fm < best.distance {
            best = Closest { distance: fm, at_s: m };
        }
        open.push((a, m, fa, fm));
        open.push((m, b, fm, fb));
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Vec2;

    fn footprint() -> ConvexPolygon2 {
        ConvexPolygon2::rectangle(Vec2::zeros(), Vec2::new(0.6, 0.4), 0.0).unwrap()
    }

    /// A robot driving along x at 1 m/s for 0.2 s and a bar crossing its path along y at 10 m/s
    /// between the two poses: at both ends of the step they are 0.6 m apart, in the middle they
    /// overlap.
    #[test]
    fn a_collision_between_the_poses_is_found() {
        let fp = footprint();
        let robot = RobotSweep {
            kinematics: Kinematics::Unicycle,
            footprint: &fp,
            state: [0.0, 0.0, 0.0],
            control: [1.0, 0.0],
            dt: 0.2,
        };
        let bar = ConvexPolygon2::rectangle(Vec2::new(0.1, -1.2), Vec2::new(0.1, 1.0), 0.0).unwrap();
        let moving = |tau: f64| bar.translated(Vec2::new(0.0, 12.0 * tau));
        let at = |tau: f64| separation(&fp, robot.pose(tau), &moving(tau)).distance;
        assert!(at(0.0) > 0.2 && at(0.2) > 0.2, "clear at both poses: {} {}", at(0.0), at(0.2));
        let c = closest_over_step(&robot, moving, 12.0);
        assert!(c.distance < -0.05, "overlap found between the poses: {c:?}");
        assert!(c.at_s > 0.0 && c.at_s < 0.2);
    }

    /// Against dense sub-sampling: never below the true minimum, at most the tolerance above it.
    #[test]
    fn the_minimum_is_within_the_tolerance_of_dense_sampling() {
        let fp = footprint();
        for (k, (v, w, vy)) in
            [(0.8, 1.2, -1.3), (1.0, -1.5, 0.4), (0.3, 0.0, 2.0), (0.0, 1.5, -0.7)].into_iter().enumerate()
        {
            let robot = RobotSweep {
                kinematics: if k % 2 == 0 { Kinematics::Unicycle } else { Kinematics::Ackermann { wheelbase: 0.5 } },
                footprint: &fp,
                state: [0.0, 0.0, 0.3],
                control: [v, if k % 2 == 0 { w } else { w / 3.0 }],
                dt: 0.2,
            };
            let shape = ConvexPolygon2::regular(Vec2::new(0.9, 0.5), 0.3, 6).unwrap();
            let twist =
                crate::model::motion::ObstacleMotion { velocity: Vec2::new(-0.5, vy), yaw_rate: 0.8, growth: 0.0 };
            let speed = twist.velocity.norm() + 0.8 * shape.radius_about(shape.centroid());
            let c = closest_over_step(&robot, |tau| twist.predict(&shape, tau), speed);
            let dense = (0..=20_000)
                .map(|i| {
                    let tau = 0.2 * i as f64 / 20_000.0;
                    separation(&fp, robot.pose(tau), &twist.predict(&shape, tau)).distance
                })
                .fold(f64::INFINITY, f64::min);
            // Dense sampling every 1e-5 s is itself within K 1e-5 / 2 (about 2e-5 m) of the true
            // minimum, which the check's sampled answer cannot undercut.
            assert!(c.distance >= dense - 2e-5, "case {k}: {} below the dense minimum {dense}", c.distance);
            assert!(c.distance <= dense + TOLERANCE_M, "case {k}: {} vs dense {dense}", c.distance);
        }
    }
}
