//! How an obstacle moves: a constant twist about its vertex centroid and a clearance that grows
//! with look-ahead, and the obstacle predicted from that motion.
//!
//! The motion is valid at the obstacle sample's own time; a prediction `dt` seconds later turns
//! the polygon by `yaw_rate * dt` about its vertex centroid (the mean of its vertices, the
//! point perception reports a velocity for) and moves it by `velocity * dt`. The prediction is
//! exact for a constant twist in the obstacle's own frame only up to how the centroid moves:
//! here the centroid moves on a straight line, the motion model of the wire (linear velocity
//! and yaw rate, both world frame, held constant).

use crate::model::geometry::{ConvexPolygon2, Vec2};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use thiserror::Error;

pub use cldnav_schema::motion::{MAX_OBSTACLE_GROWTH, MAX_OBSTACLE_SPEED, MAX_OBSTACLE_YAW_RATE};

/// Why a motion is refused; each variant names its field.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MotionError {
    /// A field is NaN or infinite.
    #[error("motion field `{0}` is not a finite number")]
    NotFinite(&'static str),
    /// The speed exceeds [`MAX_OBSTACLE_SPEED`].
    #[error("motion speed {0} m/s exceeds {MAX_OBSTACLE_SPEED} m/s")]
    TooFast(f64),
    /// The yaw rate exceeds [`MAX_OBSTACLE_YAW_RATE`] in magnitude.
    #[error("motion `yaw_rate` {0} rad/s exceeds {MAX_OBSTACLE_YAW_RATE} rad/s in magnitude")]
    YawRateTooLarge(f64),
    /// The growth is negative or above [`MAX_OBSTACLE_GROWTH`].
    #[error("motion `growth` {0} m/s must lie in [0, {MAX_OBSTACLE_GROWTH}]")]
    GrowthOutOfRange(f64),
}

/// An obstacle's motion at its sample's time. All zero means static.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ObstacleMotion {
    /// Velocity of the vertex centroid `(vx, vy)`, world frame, m/s.
    #[schemars(with = "[f64; 2]")] // nalgebra writes a vector as [x, y]
    pub velocity: Vec2,
    /// Yaw rate about the vertex centroid, rad/s (counter-clockwise positive).
    pub yaw_rate: f64,
    /// Extra clearance required per second of look-ahead, m/s (for poorly known motion).
    pub growth: f64,
}

impl ObstacleMotion {
    /// A static obstacle.
    pub const STATIC: Self = Self { velocity: Vec2::new(0.0, 0.0), yaw_rate: 0.0, growth: 0.0 };

    /// Whether the obstacle stands still and its position is certain: predicting it costs
    /// nothing and changes nothing.
    pub fn is_static(&self) -> bool {
        self.velocity.x == 0.0 && self.velocity.y == 0.0 && self.yaw_rate == 0.0 && self.growth == 0.0
    }

    /// Whether the obstacle moves (growth alone does not move it).
    pub fn moves(&self) -> bool {
        self.velocity.x != 0.0 || self.velocity.y != 0.0 || self.yaw_rate != 0.0
    }

    /// Refuses non-finite fields, speeds above [`MAX_OBSTACLE_SPEED`], yaw rates above
    /// [`MAX_OBSTACLE_YAW_RATE`] and growth outside `[0, MAX_OBSTACLE_GROWTH]` (the wire's
    /// check, `cldnav_schema::motion::check_motion`).
    pub fn validate(&self) -> Result<(), MotionError> {
        use cldnav_schema::motion::{check_motion, MotionIssue};
        check_motion(self.velocity.x, self.velocity.y, self.yaw_rate, self.growth).map_err(|issue| match issue {
            MotionIssue::NotFinite(name) => MotionError::NotFinite(name),
            MotionIssue::TooFast(v) => MotionError::TooFast(v),
            MotionIssue::YawRateTooLarge(v) => MotionError::YawRateTooLarge(v),
            MotionIssue::GrowthOutOfRange(v) => MotionError::GrowthOutOfRange(v),
        })
    }

    /// The obstacle `shape` (as sampled) predicted `dt` seconds after its sample: turned by
    /// `yaw_rate * dt` about its vertex centroid, then moved by `velocity * dt`. A static
    /// motion returns the shape unchanged (bit for bit).
    pub fn predict(&self, shape: &ConvexPolygon2, dt: f64) -> ConvexPolygon2 {
        if !self.moves() {
            return shape.clone();
        }
        let turned = if self.yaw_rate == 0.0 {
            shape.clone()
        } else {
            shape.rotated_about(shape.centroid(), self.yaw_rate * dt)
        };
        turned.translated(self.velocity * dt)
    }

    /// The extra clearance the prediction `dt` seconds ahead requires: `growth * |dt|`.
    pub fn margin(&self, dt: f64) -> f64 {
        self.growth * dt.abs()
    }
}

/// One obstacle predicted along a horizon: its shape at each step `h = 0..=H` (the step's time
/// is `lead + h * step` seconds after the obstacle's sample) and the clearance its uncertainty
/// adds there. A static obstacle holds one shape and costs nothing extra.
#[derive(Debug, Clone)]
pub struct ObstacleTrack {
    motion: ObstacleMotion,
    /// Look-ahead of step 0 from the sample, seconds (state time minus obstacle time).
    lead: f64,
    /// Step length, seconds.
    step: f64,
    /// The shape at steps `0..=H`; a single shape when the obstacle does not move.
    shapes: Vec<ConvexPolygon2>,
    /// The shape as sampled, kept for predictions between the steps (movers only).
    sampled: Option<ConvexPolygon2>,
    /// Clearance added to the planning margin per step (the planner's repair of a dip between
    /// two steps); empty normally.
    allowance: Vec<f64>,
    /// A turn the prediction takes (a mover on a lane, `model::lanes`): `(seconds after the
    /// sample, velocity from then on)`. The shape is carried unturned, as the simulator's path
    /// movers are.
    turn: Option<(f64, Vec2)>,
}

impl ObstacleTrack {
    /// A static, certain obstacle.
    pub fn fixed(shape: ConvexPolygon2) -> Self {
        Self {
            motion: ObstacleMotion::STATIC,
            lead: 0.0,
            step: 0.0,
            shapes: vec![shape],
            sampled: None,
            allowance: Vec::new(),
            turn: None,
        }
    }

    /// Every obstacle of a static, certain set.
    pub fn all_fixed(obstacles: &[ConvexPolygon2]) -> Vec<Self> {
        obstacles.iter().cloned().map(Self::fixed).collect()
    }

    /// `shape` (as sampled) with `motion`, predicted to steps `0..=horizon`, step `h` being
    /// `lead + h * step` seconds after the sample.
    pub fn new(shape: &ConvexPolygon2, motion: ObstacleMotion, lead: f64, step: f64, horizon: usize) -> Self {
        if !motion.moves() {
            let shapes = vec![shape.clone()];
            return Self { motion, lead, step, shapes, sampled: None, allowance: Vec::new(), turn: None };
        }
        let shapes = (0..=horizon).map(|h| motion.predict(shape, lead + h as f64 * step)).collect();
        Self { motion, lead, step, shapes, sampled: Some(shape.clone()), allowance: Vec::new(), turn: None }
    }

    /// `shape` (as sampled) driving at `motion`'s speed, without turning about itself, in a
    /// straight line until its centroid reaches `turn.corner`, then on in `turn.direction` at the
    /// same speed: one turn a mover on a lane may take ([`crate::model::lanes::LaneMap::turns_ahead`]).
    /// Its growth is `motion`'s; a standing `motion` gives the standing track.
    pub fn turning(
        shape: &ConvexPolygon2,
        motion: ObstacleMotion,
        turn: crate::model::lanes::Turn,
        lead: f64,
        step: f64,
        horizon: usize,
    ) -> Self {
        let speed = motion.velocity.norm();
        let to_corner = turn.corner - shape.centroid();
        let distance = to_corner.norm();
        let approach = if distance > 0.0 { to_corner * (speed / distance) } else { motion.velocity };
        let motion = ObstacleMotion { velocity: approach, yaw_rate: 0.0, ..motion };
        let mut track = Self::new(shape, motion, lead, step, horizon);
        let valid = speed > 0.0 && distance.is_finite() && turn.direction.norm().is_finite();
        if !valid {
            return track;
        }
        track.turn = Some((distance / speed, turn.direction * speed));
        track.shapes = (0..=horizon).map(|h| track.place(shape, lead + h as f64 * step)).collect();
        track
    }

    /// Whether the prediction takes a turn (a lane's, [`Self::turning`]).
    pub fn turns(&self) -> bool {
        self.turn.is_some()
    }

    /// The sampled `shape` predicted `tau` seconds after its sample.
    fn place(&self, shape: &ConvexPolygon2, tau: f64) -> ConvexPolygon2 {
        match self.turn {
            Some((at, after)) if tau > at => shape.translated(self.motion.velocity * at + after * (tau - at)),
            _ => self.motion.predict(shape, tau),
        }
    }

    /// The motion.
    pub fn motion(&self) -> ObstacleMotion {
        self.motion
    }

    /// Whether the obstacle moves.
    pub fn moves(&self) -> bool {
        self.motion.moves()
    }

    /// The shape at step `h` (the last predicted one past the horizon).
    pub fn at(&self, h: usize) -> &ConvexPolygon2 {
        let i = h.min(self.shapes.len().saturating_sub(1));
        // `shapes` is never empty (both constructors put at least one shape in).
        &self.shapes[i]
    }

    /// The shape `t` seconds after step 0 (between the steps too).
    pub fn at_time(&self, t: f64) -> Cow<'_, ConvexPolygon2> {
        match &self.sampled {
            Some(s) => Cow::Owned(self.place(s, self.lead + t)),
            None => Cow::Borrowed(self.at(0)),
        }
    }

    /// The clearance the uncertainty adds at step `h`: `growth * |lead + h step|`.
    pub fn margin(&self, h: usize) -> f64 {
        self.margin_at_time(h as f64 * self.step)
    }

    /// The clearance the uncertainty adds `t` seconds after step 0.
    pub fn margin_at_time(&self, t: f64) -> f64 {
        if self.motion.growth == 0.0 {
            0.0
        } else {
            self.motion.margin(self.lead + t)
        }
    }

    /// The clearance the planner adds to the required one at step `h`: the uncertainty margin,
    /// and for a mover half a step of its fastest point ([`Self::point_speed`] `* step / 2`),
    /// the most its distance to the robot can dip between two steps on its own account (the
    /// program constrains the steps only; see `planner::between_steps`).
    /// Plus any allowance added at `h` ([`Self::add_allowance`]).
    pub fn planning_margin(&self, h: usize) -> f64 {
        let m = self.margin(h);
        let m = if self.moves() { m + 0.5 * self.point_speed() * self.step } else { m };
        match self.allowance.get(h) {
            Some(a) if *a != 0.0 => m + a,
            _ => m,
        }
    }

    /// Asks `extra` metres more clearance at step `h` of the planner, on top of what was asked
    /// before.
    pub fn add_allowance(&mut self, h: usize, extra: f64) {
        if !extra.is_finite() || extra <= 0.0 {
            return;
        }
        if self.allowance.len() <= h {
            self.allowance.resize(h + 1, 0.0);
        }
        if let Some(a) = self.allowance.get_mut(h) {
            *a += extra;
        }
    }

    /// An upper bound of the speed of any point of the obstacle: `|v| + |yaw_rate| r` with `r`
    /// the radius about the vertex centroid.
    pub fn point_speed(&self) -> f64 {
        if !self.moves() {
            return 0.0;
        }
        let shape = self.sampled.as_ref().unwrap_or(self.at(0));
        self.motion.velocity.norm() + self.motion.yaw_rate.abs() * shape.radius_about(shape.centroid())
    }

    /// A polygon that contains the area the obstacle sweeps over the steps (grown by how far a
    /// turning obstacle bulges out of the chord between two steps, `r (1 - cos(yaw_rate step
    /// / 2))`), and the largest uncertainty margin over them. A static obstacle: itself and 0.
    pub fn swept(&self) -> (Cow<'_, ConvexPolygon2>, f64) {
        let last = self.shapes.len().saturating_sub(1);
        let margin = self.margin(0).max(self.margin(last));
        if !self.moves() {
            return (Cow::Borrowed(self.at(0)), margin);
        }
        let mut points: Vec<Vec2> = self.shapes.iter().flat_map(|s| s.vertices().iter().copied()).collect();
        let end = self.lead + last as f64 * self.step;
        let within = |at: f64| self.lead < at && at < end;
        if let (Some((at, _)), Some(s)) = (self.turn.filter(|(at, _)| within(*at)), &self.sampled) {
            // The corner lies between two steps, outside the chord between them.
            points.extend(self.place(s, at).vertices().iter().copied());
        }
        let hull = ConvexPolygon2::hull(&points).unwrap_or_else(|| self.at(0).clone());
        let shape = self.sampled.as_ref().unwrap_or(self.at(0));
        let half_turn = (0.5 * self.motion.yaw_rate.abs() * self.step).min(std::f64::consts::PI);
        let bulge = shape.radius_about(shape.centroid()) * (1.0 - half_turn.cos());
        (Cow::Owned(hull), margin + bulge)
    }
}

/// The motion of obstacle `i` of a set whose motions are `motions`: an empty list means every
/// obstacle is static, and so does an index past its end.
pub fn motion_of(motions: &[ObstacleMotion], i: usize) -> ObstacleMotion {
    motions.get(i).copied().unwrap_or(ObstacleMotion::STATIC)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> ConvexPolygon2 {
        ConvexPolygon2::rectangle(Vec2::new(1.0, 2.0), Vec2::new(2.0, 1.0), 0.0).unwrap()
    }

    #[test]
    fn a_turning_track_drives_straight_to_its_corner_then_along_the_new_direction() {
        let s = square(); // centroid (1, 2)
        let motion = ObstacleMotion { velocity: Vec2::new(-0.5, 0.0), yaw_rate: 0.2, growth: 0.1 };
        let turn =
            crate::model::lanes::Turn { after_m: 1.0, corner: Vec2::new(0.0, 2.0), direction: Vec2::new(0.0, -1.0) };
        // Step 0 is 0.4 s after the sample; steps of 0.5 s; the corner 2 s after the sample.
        let t = ObstacleTrack::turning(&s, motion, turn, 0.4, 0.5, 8);
        assert!(t.turns() && t.moves());
        assert_eq!(t.motion().yaw_rate, 0.0, "carried unturned");
        let centre = |h: usize| t.at(h).centroid();
        let close = |a: Vec2, b: Vec2| (a - b).norm() < 1e-12;
        assert!(close(centre(0), Vec2::new(0.8, 2.0)));
        assert!(close(centre(3), Vec2::new(0.05, 2.0)), "1.9 s: before the corner");
        assert!(close(centre(4), Vec2::new(0.0, 1.8)), "2.4 s: 0.4 s past it at 0.5 m/s");
        assert!(close(centre(8), Vec2::new(0.0, 0.8)));
        for h in 0..=8 {
            assert!(close(t.at_time(h as f64 * 0.5).centroid(), centre(h)), "between the steps alike, step {h}");
        }
        assert!(close(t.at_time(1.6).centroid(), Vec2::new(0.0, 2.0)), "the corner itself");
        assert_eq!(t.margin(2), motion.margin(1.4), "the growth is the mover's");
        assert_eq!(t.point_speed(), 0.5);
        // A small shape: the corner lies 48 mm off the chord between steps 3 and 4.
        let dot = ConvexPolygon2::rectangle(Vec2::new(1.0, 2.0), Vec2::new(0.02, 0.02), 0.0).unwrap();
        let small = ObstacleTrack::turning(&dot, motion, turn, 0.4, 0.5, 8);
        let (swept, _) = small.swept();
        assert!(swept.contains(Vec2::new(0.0, 2.0)), "the sweep holds the corner");
        assert!(swept.contains(Vec2::new(0.0, 0.8)) && swept.contains(Vec2::new(0.8, 2.0)));
    }

    #[test]
    fn a_turn_beyond_the_horizon_leaves_the_straight_prediction() {
        let s = square();
        let motion = ObstacleMotion { velocity: Vec2::new(-0.5, 0.0), yaw_rate: 0.0, growth: 0.0 };
        let turn =
            crate::model::lanes::Turn { after_m: 10.0, corner: Vec2::new(-9.0, 2.0), direction: Vec2::new(0.0, -1.0) };
        let t = ObstacleTrack::turning(&s, motion, turn, 0.0, 0.5, 8);
        let straight = ObstacleTrack::new(&s, motion, 0.0, 0.5, 8);
        for h in 0..=8 {
            assert_eq!(Vec::<Vec2>::from(t.at(h).clone()), Vec::<Vec2>::from(straight.at(h).clone()));
        }
        assert_eq!(Vec::<Vec2>::from(t.swept().0.into_owned()), Vec::<Vec2>::from(straight.swept().0.into_owned()));
    }

    #[test]
    fn static_motion_returns_the_shape_bit_for_bit() {
        let s = square();
        let p = ObstacleMotion::STATIC.predict(&s, 3.7);
        assert_eq!(Vec::<Vec2>::from(p), Vec::<Vec2>::from(s));
    }

    #[test]
    fn translation_matches_closed_form() {
        let m = ObstacleMotion { velocity: Vec2::new(1.5, -0.5), ..ObstacleMotion::STATIC };
        let p = m.predict(&square(), 2.0);
        for (a, b) in p.vertices().iter().zip(square().vertices()) {
            assert!((a - (b + Vec2::new(3.0, -1.0))).norm() < 1e-12);
        }
    }

    #[test]
    fn rotation_is_about_the_vertex_centroid() {
        let m = ObstacleMotion { yaw_rate: std::f64::consts::FRAC_PI_2, ..ObstacleMotion::STATIC };
        let s = square();
        let p = m.predict(&s, 1.0);
        assert!((p.centroid() - s.centroid()).norm() < 1e-12);
        // A 2 x 1 box turned a quarter turn is a 1 x 2 box about the same centre.
        let (xs, ys): (Vec<f64>, Vec<f64>) = p.vertices().iter().map(|v| (v.x, v.y)).unzip();
        let span = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min);
        assert!((span(&xs) - 1.0).abs() < 1e-12 && (span(&ys) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn margin_grows_linearly_with_look_ahead() {
        let m = ObstacleMotion { growth: 0.2, ..ObstacleMotion::STATIC };
        assert_eq!(m.margin(0.0), 0.0);
        assert!((m.margin(1.5) - 0.3).abs() < 1e-15);
        assert!(!m.moves() && !m.is_static());
    }

    #[test]
    fn validation_names_the_field() {
        let bad = |m: ObstacleMotion| m.validate().unwrap_err().to_string();
        assert!(bad(ObstacleMotion { velocity: Vec2::new(f64::NAN, 0.0), ..ObstacleMotion::STATIC }).contains("vx"));
        assert!(bad(ObstacleMotion { velocity: Vec2::new(30.0, 1.0), ..ObstacleMotion::STATIC }).contains("speed"));
        assert!(bad(ObstacleMotion { yaw_rate: -10.5, ..ObstacleMotion::STATIC }).contains("yaw_rate"));
        assert!(bad(ObstacleMotion { growth: -0.1, ..ObstacleMotion::STATIC }).contains("growth"));
        assert!(ObstacleMotion { velocity: Vec2::new(29.0, 0.0), yaw_rate: 10.0, growth: 1.0 }.validate().is_ok());
    }

    #[test]
    fn a_track_predicts_each_step_in_closed_form() {
        // Sampled 0.3 s before step 0, steps of 0.2 s.
        let (lead, step) = (0.3, 0.2);
        let s = square();
        let c = s.centroid();
        let m = ObstacleMotion { velocity: Vec2::new(1.0, -0.5), yaw_rate: 0.8, growth: 0.25 };
        let track = ObstacleTrack::new(&s, m, lead, step, 10);
        for h in [0usize, 1, 7, 10] {
            let t = lead + h as f64 * step;
            let (sin, cos) = (0.8 * t).sin_cos();
            let shape = track.at(h);
            for (p, q) in shape.vertices().iter().zip(s.vertices()) {
                let d = q - c;
                let expected = c + Vec2::new(cos * d.x - sin * d.y, sin * d.x + cos * d.y) + Vec2::new(1.0, -0.5) * t;
                assert!((p - expected).norm() < 1e-12, "step {h}: {p:?} vs {expected:?}");
            }
            assert!((track.margin(h) - 0.25 * t).abs() < 1e-15);
            let between = track.at_time(h as f64 * step);
            assert!((between.centroid() - shape.centroid()).norm() < 1e-12);
        }
        // Past the horizon: the last predicted shape.
        assert_eq!(Vec::<Vec2>::from(track.at(99).clone()), Vec::<Vec2>::from(track.at(10).clone()));
        // Its fastest point: |v| + |yaw rate| r about the centroid.
        let r = s.radius_about(c);
        assert!((track.point_speed() - (1.25f64.sqrt() + 0.8 * r)).abs() < 1e-12);
        // The planning margin adds half a step of that speed to the uncertainty margin.
        assert!((track.planning_margin(3) - (track.margin(3) + 0.5 * track.point_speed() * step)).abs() < 1e-15);
    }

    #[test]
    fn a_static_track_is_the_shape_and_costs_nothing() {
        let s = square();
        let track = ObstacleTrack::new(&s, ObstacleMotion::STATIC, 0.7, 0.2, 20);
        for h in [0, 5, 20] {
            assert_eq!(Vec::<Vec2>::from(track.at(h).clone()), Vec::<Vec2>::from(s.clone()));
            assert_eq!(track.margin(h), 0.0);
            assert_eq!(track.planning_margin(h), 0.0);
        }
        assert_eq!(track.point_speed(), 0.0);
        let (swept, extra) = track.swept();
        assert_eq!(Vec::<Vec2>::from(swept.into_owned()), Vec::<Vec2>::from(s));
        assert_eq!(extra, 0.0);
    }

    #[test]
    fn the_swept_area_holds_the_obstacle_between_the_steps() {
        let s = square();
        let m = ObstacleMotion { velocity: Vec2::new(-1.2, 0.7), yaw_rate: 1.5, growth: 0.1 };
        let track = ObstacleTrack::new(&s, m, 0.1, 0.2, 20);
        let (swept, extra) = track.swept();
        assert!(
            (extra - (0.1 * (0.1 + 20.0 * 0.2) + s.radius_about(s.centroid()) * (1.0 - (0.15f64).cos()))).abs() < 1e-12
        );
        for k in 0..=400 {
            let shape = track.at_time(k as f64 * 0.01);
            for v in shape.vertices() {
                // Inside the hull, or out by at most the bulge allowance.
                let outside =
                    swept.normals().iter().zip(swept.offsets()).map(|(n, o)| n.dot(v) - o).fold(f64::MIN, f64::max);
                assert!(outside <= extra - 0.1 * 4.1 + 1e-12, "t = {}: {v:?} out by {outside}", k as f64 * 0.01);
            }
        }
    }

    #[test]
    fn missing_motions_are_static() {
        assert!(motion_of(&[], 3).is_static());
        let m = ObstacleMotion { yaw_rate: 1.0, ..ObstacleMotion::STATIC };
        assert_eq!(motion_of(&[m], 0), m);
    }
}
