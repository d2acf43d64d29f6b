//! Convex polygons: validation, H-representation, inflation, and exact distances with parry.
//!
//! A polygon is stored counter-clockwise. Its H-representation `{z : H z <= h}` has unit-norm
//! rows, so that for the dual collision constraints `||H^T lambda||_2 <= 1` bounds a distance.
//!
//! The points and poses are here; [`ConvexPolygon2`] and its construction in `shapes`, the
//! distances and membership tests in `queries`, half-plane clipping in `clipping`, all
//! re-exported from this module.

use nalgebra::Vector2;
use parry2d_f64::math::{Pose, Vector};

mod clipping;
mod queries;
mod shapes;

pub use clipping::{clip_half_plane, clip_to_box, Crossing};
pub use queries::{distance, point_in_simple_polygon, segment_crosses, separating_axis, separation, Separation};
pub use shapes::{ConvexPolygon2, PolygonError};

/// A 2-D point or vector in metres.
pub type Vec2 = Vector2<f64>;

/// A planar pose: position and heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose2 {
    /// Position in metres.
    pub p: Vec2,
    /// Heading in radians.
    pub theta: f64,
}

impl Pose2 {
    /// Builds a pose from coordinates.
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { p: Vec2::new(x, y), theta }
    }

    /// `R(theta) z + p`: a body-frame point in the world frame.
    pub fn apply(&self, z: Vec2) -> Vec2 {
        let (s, c) = self.theta.sin_cos();
        self.p + Vec2::new(c * z.x - s * z.y, s * z.x + c * z.y)
    }

    /// The pose as parry's isometry (the queries hand it to parry).
    fn parry(&self) -> Pose {
        Pose::new(Vector::new(self.p.x, self.p.y), self.theta)
    }
}
