//! A scripted obstacle of a scenario: where it is at any simulated time, exactly, and what a
//! perception stack would report about it (its current velocity).
//!
//! Two scripts: a constant twist (the vertex centroid moves on a straight line, the polygon turns
//! about it: the planner's own motion model, so its prediction of such a mover is exact), and a
//! path of waypoints driven at a constant speed, back and forth or in a loop, translating only.
//! Both stand still for a start delay first. A path mover turns at its corners without warning:
//! its reported velocity is that of the segment it is on, so a planner that extrapolates it
//! mispredicts it around a corner, as it would a real one.

use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::model::motion::ObstacleMotion;

/// How a path mover repeats its path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathMode {
    /// To the last waypoint, then back the same way, and again.
    BackAndForth,
    /// To the last waypoint, straight back to the start, and again.
    Loop,
    /// To the last waypoint, and it stays there (its reported velocity zero from then on).
    Once,
}

/// A mover's script.
#[derive(Debug, Clone, PartialEq)]
pub enum Script {
    /// Constant velocity of the vertex centroid and yaw rate about it, world frame.
    Twist {
        /// Velocity, m/s.
        velocity: Vec2,
        /// Yaw rate, rad/s.
        yaw_rate: f64,
    },
    /// Waypoints of the vertex centroid (the first is its position at time 0) at `speed`.
    Path {
        /// Centroid positions, at least two, consecutive ones distinct.
        waypoints: Vec<Vec2>,
        /// Speed along the path, m/s (positive).
        speed: f64,
        /// How the path repeats.
        mode: PathMode,
    },
}

/// A moving obstacle: its script, its start delay, and what the planner is told beyond the
/// truth (uncertainty growth, noise on the velocity).
#[derive(Debug, Clone, PartialEq)]
pub struct Mover {
    /// How it moves.
    pub script: Script,
    /// Seconds it stands still at its time-0 pose first.
    pub start_delay_s: f64,
    /// Growth of the clearance the planner is told, m/s of look-ahead.
    pub growth: f64,
    /// Standard deviation of the noise on each reported velocity component, m/s.
    pub velocity_noise: f64,
}

/// Where a mover is relative to its time-0 pose: the centroid's displacement and the turn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Displacement {
    /// Displacement of the vertex centroid, metres.
    pub offset: Vec2,
    /// Turn about the vertex centroid, radians (counter-clockwise).
    pub angle: f64,
}

impl Mover {
    /// Its displacement at simulated time `t` (seconds; before the delay, none).
    pub fn displacement(&self, t: f64) -> Displacement {
        let tau = (t - self.start_delay_s).max(0.0);
        match &self.script {
            Script::Twist { velocity, yaw_rate } => Displacement { offset: velocity * tau, angle: yaw_rate * tau },
            Script::Path { waypoints, speed, mode } => {
                let (p, _) = along(waypoints, *mode, speed * tau);
                let start = waypoints.first().copied().unwrap_or(p);
                Displacement { offset: p - start, angle: 0.0 }
            }
        }
    }

    /// Its true velocity and yaw rate at time `t` (zero before the delay; on a path, the
    /// velocity of the segment it is on, the next segment's at a corner).
    pub fn velocity(&self, t: f64) -> (Vec2, f64) {
        if t < self.start_delay_s {
            return (Vec2::zeros(), 0.0);
        }
        match &self.script {
            Script::Twist { velocity, yaw_rate } => (*velocity, *yaw_rate),
            Script::Path { waypoints, speed, mode } => {
                let (_, dir) = along(waypoints, *mode, speed * (t - self.start_delay_s));
                (dir * *speed, 0.0)
            }
        }
    }

    /// The polygon `initial` (its time-0 shape) at time `t`.
    pub fn shape_at(&self, initial: &ConvexPolygon2, t: f64) -> ConvexPolygon2 {
        let d = self.displacement(t);
        let turned = if d.angle == 0.0 { initial.clone() } else { initial.rotated_about(initial.centroid(), d.angle) };
        if d.offset == Vec2::zeros() {
            turned
        } else {
            turned.translated(d.offset)
        }
    }

    /// The motion a perfect perception stack reports at time `t`: the true current velocity
    /// and yaw rate, and the scenario's growth.
    pub fn reported(&self, t: f64) -> ObstacleMotion {
        let (velocity, yaw_rate) = self.velocity(t);
        ObstacleMotion { velocity, yaw_rate, growth: self.growth }
    }

    /// Upper bound of the speed of any point of the polygon `initial` over all time, m/s:
    /// `|v| + |yaw rate| r`, `r` the polygon's radius about its vertex centroid (for the
    /// simulator's continuous collision check).
    pub fn point_speed_bound(&self, initial: &ConvexPolygon2) -> f64 {
        match &self.script {
            Script::Twist { velocity, yaw_rate } => {
                velocity.norm() + yaw_rate.abs() * initial.radius_about(initial.centroid())
            }
            Script::Path { speed, .. } => *speed,
        }
    }
}

/// The point at arc length `s` along the path (repeated per `mode`) and the unit direction of
/// travel there. `waypoints` has at least two points, consecutive ones distinct (validated);
/// a path without length leaves the mover at its first point, standing.
fn along(waypoints: &[Vec2], mode: PathMode, s: f64) -> (Vec2, Vec2) {
    let mut legs: Vec<(Vec2, Vec2)> = waypoints.windows(2).map(|w| (w[0], w[1])).collect();
    match mode {
        PathMode::BackAndForth => {
            let back: Vec<(Vec2, Vec2)> = legs.iter().rev().map(|&(a, b)| (b, a)).collect();
            legs.extend(back);
        }
        PathMode::Loop => {
            if let (Some(&last), Some(&first)) = (waypoints.last(), waypoints.first()) {
                if (last - first).norm() > 0.0 {
                    legs.push((last, first));
                }
            }
        }
        PathMode::Once => {
            let length: f64 = legs.iter().map(|(a, b)| (b - a).norm()).sum();
            if s >= length {
                return (waypoints.last().copied().unwrap_or_else(Vec2::zeros), Vec2::zeros());
            }
        }
    }
    let period: f64 = legs.iter().map(|(a, b)| (b - a).norm()).sum();
    if legs.is_empty() || period.is_nan() || period <= 0.0 || !s.is_finite() {
        return (waypoints.first().copied().unwrap_or_else(Vec2::zeros), Vec2::zeros());
    }
    let mut rest = s.rem_euclid(period);
    for (a, b) in &legs {
        let len = (b - a).norm();
        if rest < len {
            let dir = (b - a) / len;
            return (a + dir * rest, dir);
        }
        rest -= len;
    }
    // Rounding left `rest` a hair past the last leg: the start of the period.
    let (a, b) = legs[0];
    (a, (b - a) / (b - a).norm())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(mode: PathMode, delay: f64) -> Mover {
        Mover {
            script: Script::Path {
                waypoints: vec![Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0), Vec2::new(4.0, 3.0)],
                speed: 2.0,
                mode,
            },
            start_delay_s: delay,
            growth: 0.0,
            velocity_noise: 0.0,
        }
    }

    fn close(a: Vec2, b: Vec2) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn a_twist_moves_and_turns_in_closed_form() {
        let m = Mover {
            script: Script::Twist { velocity: Vec2::new(1.5, -0.5), yaw_rate: 0.3 },
            start_delay_s: 1.0,
            growth: 0.2,
            velocity_noise: 0.0,
        };
        let square = ConvexPolygon2::rectangle(Vec2::new(2.0, 1.0), Vec2::new(2.0, 1.0), 0.0).unwrap();
        assert_eq!(m.displacement(0.7), Displacement { offset: Vec2::zeros(), angle: 0.0 });
        let d = m.displacement(3.0);
        assert!(close(d.offset, Vec2::new(3.0, -1.0)) && (d.angle - 0.6).abs() < 1e-15);
        let s = m.shape_at(&square, 3.0);
        assert!(close(s.centroid(), Vec2::new(5.0, 0.0)));
        let expected = ConvexPolygon2::rectangle(Vec2::new(5.0, 0.0), Vec2::new(2.0, 1.0), 0.6).unwrap();
        for v in expected.vertices() {
            assert!(s.vertices().iter().any(|w| close(*v, *w)), "{v:?} in {:?}", s.vertices());
        }
        assert_eq!(m.velocity(0.5), (Vec2::zeros(), 0.0), "standing still before the delay");
        assert_eq!(m.reported(2.0), ObstacleMotion { velocity: Vec2::new(1.5, -0.5), yaw_rate: 0.3, growth: 0.2 });
        let r = square.radius_about(square.centroid());
        assert!((m.point_speed_bound(&square) - (Vec2::new(1.5, -0.5).norm() + 0.3 * r)).abs() < 1e-15);
    }

    #[test]
    fn a_path_back_and_forth_reverses_at_its_end() {
        let m = path(PathMode::BackAndForth, 0.0);
        // 7 m out, 7 m back at 2 m/s: a period of 7 s.
        assert!(close(m.displacement(1.0).offset, Vec2::new(2.0, 0.0)));
        assert!(close(m.displacement(2.5).offset, Vec2::new(4.0, 1.0)));
        assert_eq!(m.velocity(2.5).0, Vec2::new(0.0, 2.0));
        assert!(close(m.displacement(3.5).offset, Vec2::new(4.0, 3.0)));
        assert!(close(m.displacement(4.0).offset, Vec2::new(4.0, 2.0)), "on its way back");
        assert_eq!(m.velocity(4.0).0, Vec2::new(0.0, -2.0));
        assert!(close(m.displacement(6.0).offset, Vec2::new(2.0, 0.0)));
        assert_eq!(m.velocity(6.0).0, Vec2::new(-2.0, 0.0));
        assert!(close(m.displacement(7.0 + 1.0).offset, Vec2::new(2.0, 0.0)), "periodic");
    }

    #[test]
    fn a_path_loop_closes_back_to_the_start() {
        let m = path(PathMode::Loop, 0.0);
        // 4 + 3 + 5 = 12 m at 2 m/s: a period of 6 s; the closing leg runs from (4, 3) to 0.
        assert!(close(m.displacement(4.75).offset, Vec2::new(4.0, 3.0) * 0.5));
        let (v, w) = m.velocity(4.75);
        assert!(close(v, Vec2::new(-1.6, -1.2)) && w == 0.0);
        assert!(close(m.displacement(6.5).offset, Vec2::new(1.0, 0.0)), "periodic");
    }

    #[test]
    fn a_path_once_stops_at_its_last_waypoint() {
        let m = path(PathMode::Once, 1.0);
        // 7 m at 2 m/s after a 1 s delay: it arrives at 4.5 s and stays.
        assert!(close(m.displacement(3.5).offset, Vec2::new(4.0, 1.0)));
        assert_eq!(m.velocity(3.5).0, Vec2::new(0.0, 2.0));
        for t in [4.5, 5.0, 100.0] {
            assert!(close(m.displacement(t).offset, Vec2::new(4.0, 3.0)), "parked at {t} s");
            assert_eq!(m.velocity(t).0, Vec2::zeros(), "standing at {t} s");
        }
    }

    #[test]
    fn a_start_delay_holds_the_mover_then_shifts_its_clock() {
        let m = path(PathMode::BackAndForth, 2.0);
        assert_eq!(m.displacement(1.9).offset, Vec2::zeros());
        assert_eq!(m.velocity(1.9).0, Vec2::zeros());
        assert!(close(m.displacement(3.0).offset, path(PathMode::BackAndForth, 0.0).displacement(1.0).offset));
        assert_eq!(m.velocity(2.0).0, Vec2::new(2.0, 0.0), "moving from the delay on");
    }
}
