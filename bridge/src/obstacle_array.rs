//! Tracked obstacles in: `costmap_converter/ObstacleArrayMsg` into convex polygons with their
//! motions, as the daemon takes them.
//!
//! Each outline becomes the convex hull of its vertices grown by `radius` (a point with a radius
//! is a circle, a line with one a capsule: both circumscribed, so the polygon covers the shape).
//! A point or a line without a radius gets [`MIN_RADIUS_M`]: the daemon plans against areas. The
//! velocity is the twist's `linear.x`, `linear.y` and `angular.z`; the covariance's larger
//! variance of `vx` and `vy` gives the growth, two standard deviations per second, as the
//! perception crate reports its own tracks.

use cldnav_schema::capacity::MAX_VERTICES;
use cldnav_schema::motion::{MotionWire, MAX_OBSTACLE_GROWTH};
use parry2d_f64::math::Vector;
use thiserror::Error;

use crate::frames::{check_frame, FrameError};
use crate::msg::costmap_converter::{ObstacleArrayMsg, ObstacleMsg};
use crate::obstacle_set::Shapes;

/// Radius given to a point or a line that has none, metres.
pub const MIN_RADIUS_M: f64 = 0.05;

/// Why an obstacle of the array is not used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ObstacleArrayError {
    /// The array (or one obstacle) is in another frame.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// An obstacle has no vertices, or a number that is not finite.
    #[error("obstacle {index} (id {id}): {what}")]
    Obstacle {
        /// Its index in the array.
        index: usize,
        /// Its id.
        id: i64,
        /// What is wrong.
        what: &'static str,
    },
}

/// The array's obstacles as polygons (counter-clockwise) and motions, in order; the first
/// obstacle that cannot be used refuses the whole array (a tracker that sends one broken
/// obstacle is not trusted for the others).
pub fn polygons(array: &ObstacleArrayMsg, frame: &str) -> Result<Shapes, ObstacleArrayError> {
    check_frame("obstacle array", &array.header.frame_id, frame)?;
    let mut polygons = Vec::with_capacity(array.obstacles.len());
    let mut motions = Vec::with_capacity(array.obstacles.len());
    for (index, o) in array.obstacles.iter().enumerate() {
        if !o.header.frame_id.is_empty() {
            check_frame("obstacle", &o.header.frame_id, frame)?;
        }
        let bad = |what| ObstacleArrayError::Obstacle { index, id: o.id, what };
        polygons.push(outline(o).map_err(bad)?);
        motions.push(motion(o).map_err(bad)?);
    }
    Ok(Shapes::moving(polygons, motions))
}

fn outline(o: &ObstacleMsg) -> Result<Vec<[f64; 2]>, &'static str> {
    let points: Vec<Vector> = o.polygon.points.iter().map(|p| Vector::new(f64::from(p.x), f64::from(p.y))).collect();
    if points.is_empty() {
        return Err("no vertices");
    }
    if points.iter().any(|p| !(p.x.is_finite() && p.y.is_finite())) || !o.radius.is_finite() || o.radius < 0.0 {
        return Err("a vertex or the radius is not a finite number (or the radius is negative)");
    }
    let radius = if points.len() < 3 { o.radius.max(MIN_RADIUS_M) } else { o.radius };
    let grown: Vec<Vector> =
        if radius > 0.0 { points.iter().flat_map(|p| around(*p, radius, points.len())).collect() } else { points };
    let hull = if grown.len() < 3 { grown } else { parry2d_f64::transformation::convex_hull(&grown) };
    if hull.len() < 3 || hull.len() > MAX_VERTICES {
        return Err("its outline grown by its radius is no polygon of 3 to 16 vertices");
    }
    Ok(hull.iter().map(|v| [v.x, v.y]).collect())
}

/// The vertices of a polygon circumscribing the circle of `radius` about `p`: an octagon for a
/// point or a line (at most 16 hull vertices), a square for a polygon's vertex.
fn around(p: Vector, radius: f64, vertices: usize) -> Vec<Vector> {
    let sides = if vertices <= 2 { 8 } else { 4 };
    let r = radius / (std::f64::consts::PI / sides as f64).cos();
    (0..sides)
        .map(|k| {
            let a = std::f64::consts::TAU * (k as f64 + 0.5) / sides as f64;
            p + Vector::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

fn motion(o: &ObstacleMsg) -> Result<MotionWire, &'static str> {
    let t = o.velocities.twist;
    let (vx, vy, yaw_rate) = (t.linear.x, t.linear.y, t.angular.z);
    let c = &o.velocities.covariance;
    let variance = c[0].max(c[7]);
    if !(vx.is_finite() && vy.is_finite() && yaw_rate.is_finite() && variance.is_finite()) {
        return Err("its velocity or covariance is not a finite number");
    }
    let growth = (2.0 * variance.max(0.0).sqrt()).min(MAX_OBSTACLE_GROWTH);
    Ok(MotionWire { vx, vy, yaw_rate, growth })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::geometry_msgs::Point32;

    fn obstacle(points: &[[f32; 2]], radius: f64) -> ObstacleMsg {
        let mut o = ObstacleMsg { id: 7, radius, ..ObstacleMsg::default() };
        o.polygon.points = points.iter().map(|p| Point32 { x: p[0], y: p[1], z: 0.0 }).collect();
        o
    }

    fn array(obstacles: Vec<ObstacleMsg>) -> ObstacleArrayMsg {
        let mut a = ObstacleArrayMsg { obstacles, ..ObstacleArrayMsg::default() };
        a.header.frame_id = "map".into();
        a
    }

    #[test]
    fn a_circle_is_circumscribed_and_a_polygon_kept() {
        let mut moving = obstacle(&[[1.0, 2.0]], 0.3);
        moving.velocities.twist.linear.x = 0.5;
        moving.velocities.covariance[7] = 0.04;
        let square = obstacle(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], 0.0);
        let Shapes { polygons: polys, motions } = polygons(&array(vec![moving, square]), "map").unwrap();
        assert_eq!(polys[0].len(), 8);
        for v in &polys[0] {
            let d = (v[0] - 1.0).hypot(v[1] - 2.0);
            assert!(d > 0.3 && d < 0.33, "{d}");
        }
        assert!(cldnav_schema::validate::check_convex(&polys[0]).is_ok());
        assert_eq!(polys[1].len(), 4);
        assert_eq!(motions[0], MotionWire { vx: 0.5, vy: 0.0, yaw_rate: 0.0, growth: 0.4 });
        assert_eq!(motions[1], MotionWire::STATIC);
    }

    #[test]
    fn a_line_without_radius_gets_the_minimum_and_broken_obstacles_refuse_the_array() {
        let polys = polygons(&array(vec![obstacle(&[[0.0, 0.0], [2.0, 0.0]], 0.0)]), "map").unwrap().polygons;
        let ys: Vec<f64> = polys[0].iter().map(|v| v[1]).collect();
        assert!(ys.iter().all(|y| y.abs() <= MIN_RADIUS_M * 1.1) && ys.iter().any(|y| *y > 0.04), "{ys:?}");
        for broken in [obstacle(&[], 0.0), obstacle(&[[f32::NAN, 0.0]], 0.1), obstacle(&[[0.0, 0.0]], -1.0)] {
            let r = polygons(&array(vec![obstacle(&[[5.0, 5.0]], 0.2), broken]), "map");
            assert!(matches!(r, Err(ObstacleArrayError::Obstacle { index: 1, id: 7, .. })), "{r:?}");
        }
        let mut other = array(vec![]);
        other.header.frame_id = "odom".into();
        assert!(matches!(polygons(&other, "map"), Err(ObstacleArrayError::Frame(_))));
    }
}
