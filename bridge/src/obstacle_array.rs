//! Tracked obstacles in: `costmap_converter/ObstacleArrayMsg` into convex polygons with their
//! motions, as the daemon takes them.
//!
//! Each outline becomes the convex hull of its vertices grown by `radius` (a point with a radius
//! is a circle, a line with one a capsule, both circumscribed by octagons; a polygon's edges move
//! out by the radius with mitred corners: the polygon covers the shape).
//! A point or a line without a radius gets [`MIN_RADIUS_M`]: the daemon plans against areas. The
//! velocity is the twist's `linear.x`, `linear.y` and `angular.z`; the covariance's larger
//! variance of `vx` and `vy` gives the growth, two standard deviations per second, as the
//! perception crate reports its own tracks.

use cldnav_schema::capacity::{MAX_COORDINATE, MAX_VERTICES};
use cldnav_schema::motion::{MotionWire, MAX_OBSTACLE_GROWTH};
use parry2d_f64::math::Vector;
use thiserror::Error;

use crate::frames::{check_frame, FrameError};
use crate::msg::costmap_converter::{ObstacleArrayMsg, ObstacleMsg};
use crate::obstacle_set::Shapes;

/// Radius given to a point or a line that has none, metres.
pub const MIN_RADIUS_M: f64 = 0.05;
/// Largest radius taken, metres.
pub const MAX_RADIUS_M: f64 = 10.0;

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
    let far = |v: f64| !v.is_finite() || v.abs() > MAX_COORDINATE;
    if points.iter().any(|p| far(p.x) || far(p.y)) {
        return Err("a vertex is not a finite number within 1e6 m");
    }
    if !(o.radius >= 0.0 && o.radius <= MAX_RADIUS_M) {
        return Err("the radius is not a number in [0, 10] m");
    }
    let hull = cldnav_perception::convex_hull(&points);
    let grown = if hull.len() < 3 {
        let around: Vec<Vector> = hull.iter().flat_map(|p| octagon(*p, o.radius.max(MIN_RADIUS_M))).collect();
        cldnav_perception::convex_hull(&around)
    } else {
        offset(&hull, o.radius)
    };
    let vertices: Vec<[f64; 2]> = grown.iter().map(|v| [v.x, v.y]).collect();
    if vertices.len() > MAX_VERTICES || cldnav_schema::validate::check_convex(&vertices).is_err() {
        return Err("its outline grown by its radius is no convex polygon of 3 to 16 vertices");
    }
    Ok(vertices)
}

/// The vertices of an octagon circumscribing the circle of `radius` about `p`.
fn octagon(p: Vector, radius: f64) -> Vec<Vector> {
    let r = radius / (std::f64::consts::PI / 8.0).cos();
    (0..8)
        .map(|k| {
            let a = std::f64::consts::TAU * (k as f64 + 0.5) / 8.0;
            p + Vector::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

/// The convex polygon `hull` with every edge moved out by `r`, its corners mitred (the same
/// vertices, so it covers the polygon grown by a disc of radius `r`).
fn offset(hull: &[Vector], r: f64) -> Vec<Vector> {
    let n = hull.len();
    let area2: f64 = (0..n).map(|i| hull[i].perp_dot(hull[(i + 1) % n])).sum();
    let ccw: Vec<Vector> = if area2 < 0.0 { hull.iter().rev().copied().collect() } else { hull.to_vec() };
    if r == 0.0 {
        return ccw;
    }
    let normal = |a: Vector, b: Vector| {
        let d = (b - a).normalize();
        Vector::new(d.y, -d.x)
    };
    (0..n)
        .map(|i| {
            let (prev, here, next) = (ccw[(i + n - 1) % n], ccw[i], ccw[(i + 1) % n]);
            let (n1, n2) = (normal(prev, here), normal(here, next));
            here + (n1 + n2) * (r / (1.0 + n1.dot(n2)))
        })
        .collect()
}

fn motion(o: &ObstacleMsg) -> Result<MotionWire, &'static str> {
    let t = o.velocities.twist;
    let (vx, vy, yaw_rate) = (t.linear.x, t.linear.y, t.angular.z);
    let c = &o.velocities.covariance;
    if !(c[0].is_finite() && c[7].is_finite()) {
        return Err("its velocity covariance is not a finite number");
    }
    let growth = (2.0 * c[0].max(c[7]).max(0.0).sqrt()).min(MAX_OBSTACLE_GROWTH);
    let m = MotionWire { vx, vy, yaw_rate, growth };
    // The daemon's own check: finite, at most its speed and turn rate.
    cldnav_schema::validate::motion(0, &m).map_err(|_| "its velocity is not finite or beyond what the daemon takes")?;
    Ok(m)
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
    fn a_polygon_with_a_radius_keeps_its_vertices_with_edges_moved_out() {
        // Clockwise on purpose: the outline comes out counter-clockwise.
        let square = obstacle(&[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]], 0.5);
        let p = polygons(&array(vec![square]), "map").unwrap().polygons.remove(0);
        assert_eq!(p.len(), 4);
        for v in &p {
            assert!((v[0] - 0.5).abs() > 0.999 && (v[1] - 0.5).abs() > 0.999, "{p:?}");
        }
        // Coincident points are a point: a circle of the minimum radius, no panic.
        let p = polygons(&array(vec![obstacle(&[[1.0, 1.0]; 3], 0.0)]), "map").unwrap().polygons.remove(0);
        assert_eq!(p.len(), 8);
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
        let mut fast = obstacle(&[[5.0, 5.0]], 0.2);
        fast.velocities.twist.linear.x = 100.0;
        let mut unsure = obstacle(&[[5.0, 5.0]], 0.2);
        unsure.velocities.covariance[0] = f64::NAN;
        for broken in [fast, unsure, obstacle(&[[0.0, 0.0]], 1e308), obstacle(&[[2e6, 0.0]], 0.1)] {
            assert!(polygons(&array(vec![broken.clone()]), "map").is_err(), "{broken:?}");
        }
        let mut other = array(vec![]);
        other.header.frame_id = "odom".into();
        assert!(matches!(polygons(&other, "map"), Err(ObstacleArrayError::Frame(_))));
    }
}
