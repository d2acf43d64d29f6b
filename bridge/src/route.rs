//! Routes in: a global planner's `nav_msgs/Path` or RViz's goal (`geometry_msgs/PoseStamped`)
//! into the waypoints of the daemon's reference. The daemon starts the reference where the robot
//! is, so a goal is one waypoint: a straight reference to it.

use cldnav_schema::capacity::{MAX_COORDINATE, MAX_WAYPOINTS};
use thiserror::Error;

use crate::frames::{check_frame, FrameError};
use crate::msg::geometry_msgs::PoseStamped;
use crate::msg::nav_msgs::Path;

/// Why a route is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RouteError {
    /// The route (or one of its poses) is in another frame.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// The path has no poses.
    #[error("the path has no poses")]
    Empty,
    /// A coordinate is not finite or beyond the wire's range.
    #[error("route pose {index} has a coordinate that is not finite or beyond {MAX_COORDINATE} m")]
    Coordinate {
        /// Which pose.
        index: usize,
    },
}

/// The reference for a goal: straight to its position (its heading is not planned for).
pub fn goal_reference(goal: &PoseStamped, frame: &str) -> Result<Vec<[f64; 2]>, RouteError> {
    check_frame("goal_pose", &goal.header.frame_id, frame)?;
    Ok(vec![point(goal, 0)?])
}

/// The reference for a path: its positions (a pose's own frame, when set, must be the fixed
/// one), consecutive duplicates dropped, thinned to the wire's 64 waypoints by keeping the
/// poses nearest to equal steps of arc length; the first and last are kept exactly.
pub fn path_reference(path: &Path, frame: &str) -> Result<Vec<[f64; 2]>, RouteError> {
    check_frame("path", &path.header.frame_id, frame)?;
    let mut points: Vec<[f64; 2]> = Vec::with_capacity(path.poses.len());
    for (index, pose) in path.poses.iter().enumerate() {
        if !pose.header.frame_id.is_empty() {
            check_frame("path pose", &pose.header.frame_id, frame)?;
        }
        let p = point(pose, index)?;
        if points.last() != Some(&p) {
            points.push(p);
        }
    }
    if points.is_empty() {
        return Err(RouteError::Empty);
    }
    Ok(thinned(&points, MAX_WAYPOINTS))
}

fn point(pose: &PoseStamped, index: usize) -> Result<[f64; 2], RouteError> {
    let p = pose.pose.position;
    let ok = |v: f64| v.is_finite() && v.abs() <= MAX_COORDINATE;
    if ok(p.x) && ok(p.y) {
        Ok([p.x, p.y])
    } else {
        Err(RouteError::Coordinate { index })
    }
}

/// At most `keep` (at least 2) of `points`, first and last included, spread by arc length.
fn thinned(points: &[[f64; 2]], keep: usize) -> Vec<[f64; 2]> {
    if points.len() <= keep {
        return points.to_vec();
    }
    let mut arc = Vec::with_capacity(points.len());
    let mut total = 0.0;
    arc.push(0.0);
    for w in points.windows(2) {
        total += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        arc.push(total);
    }
    let mut out = Vec::with_capacity(keep);
    let mut k = 0;
    for i in 0..keep {
        let target = total * i as f64 / (keep - 1) as f64;
        while k + 1 < points.len() && arc[k + 1] <= target {
            k += 1;
        }
        let nearest = if k + 1 < points.len() && arc[k + 1] - target < target - arc[k] { k + 1 } else { k };
        if out.last() != Some(&points[nearest]) {
            out.push(points[nearest]);
        }
    }
    if let (Some(last), Some(end)) = (out.last_mut(), points.last()) {
        *last = *end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64, y: f64, frame: &str) -> PoseStamped {
        let mut p = PoseStamped::default();
        p.header.frame_id = frame.into();
        p.pose.position.x = x;
        p.pose.position.y = y;
        p
    }

    #[test]
    fn a_goal_is_one_waypoint_in_the_fixed_frame() {
        assert_eq!(goal_reference(&pose(5.0, 1.0, "map"), "map").unwrap(), vec![[5.0, 1.0]]);
        assert!(matches!(goal_reference(&pose(5.0, 1.0, "odom"), "map"), Err(RouteError::Frame(_))));
        assert_eq!(goal_reference(&pose(f64::NAN, 1.0, "map"), "map"), Err(RouteError::Coordinate { index: 0 }));
    }

    #[test]
    fn a_long_path_is_thinned_to_the_wire_keeping_its_ends() {
        let mut path = Path::default();
        path.header.frame_id = "map".into();
        path.poses = (0..=1000).map(|i| pose(0.01 * i as f64, (0.01 * i as f64).sin(), "")).collect();
        let r = path_reference(&path, "map").unwrap();
        assert!(r.len() <= MAX_WAYPOINTS && r.len() >= MAX_WAYPOINTS - 1, "{}", r.len());
        assert_eq!(r[0], [0.0, 0.0]);
        assert_eq!(*r.last().unwrap(), [10.0, 10f64.sin()]);
        // Spread evenly: no step more than twice the mean.
        let steps: Vec<f64> = r.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).collect();
        let mean = steps.iter().sum::<f64>() / steps.len() as f64;
        assert!(steps.iter().all(|s| *s < 2.0 * mean), "{steps:?}");
    }

    #[test]
    fn paths_that_cannot_be_followed_are_refused() {
        let mut path = Path::default();
        path.header.frame_id = "map".into();
        assert_eq!(path_reference(&path, "map"), Err(RouteError::Empty));
        path.poses = vec![pose(1.0, 1.0, ""), pose(1.0, 1.0, "")];
        assert_eq!(path_reference(&path, "map").unwrap(), vec![[1.0, 1.0]]);
        path.poses.push(pose(2.0, 1e7, ""));
        assert_eq!(path_reference(&path, "map"), Err(RouteError::Coordinate { index: 2 }));
        path.poses = vec![pose(1.0, 1.0, "odom")];
        assert!(matches!(path_reference(&path, "map"), Err(RouteError::Frame(_))));
    }
}
