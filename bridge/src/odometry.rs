//! Odometry in: the robot's pose and measured control, and a short history of poses so that a
//! scan is placed where the robot was when it was taken.

use std::collections::VecDeque;

use thiserror::Error;

use crate::frames::{check_frame, FrameError};
use crate::msg::nav_msgs::Odometry;

/// One odometry sample, in the fixed frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// When it was measured, ns since the Unix epoch.
    pub stamp_ns: u64,
    /// `(x, y, theta)`.
    pub pose: [f64; 3],
    /// `(v, omega)`: forward speed and yaw rate in the body frame.
    pub control: [f64; 2],
}

/// Why an odometry message is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OdometryError {
    /// Its pose is in another frame.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// Its twist is in another frame than the robot's body.
    #[error("odometry twist is in frame `{got}`, the robot's body frame is `{want}`")]
    ChildFrame {
        /// `child_frame_id`.
        got: String,
        /// The bridge's `base_frame`.
        want: String,
    },
    /// A number is NaN or infinite, or the orientation is no rotation.
    #[error("odometry `{0}` is not a finite number (or the orientation has zero norm)")]
    NotFinite(&'static str),
    /// The stamp is before the Unix epoch or malformed.
    #[error("odometry stamp {sec} s {nanosec} ns is not a time after the Unix epoch")]
    Stamp {
        /// Seconds.
        sec: i32,
        /// Nanoseconds.
        nanosec: u32,
    },
}

/// The robot's state from an odometry message in `frame` with its twist in `base_frame`.
pub fn robot_state(odom: &Odometry, frame: &str, base_frame: &str) -> Result<RobotState, OdometryError> {
    check_frame("odometry", &odom.header.frame_id, frame)?;
    if odom.child_frame_id != base_frame {
        return Err(OdometryError::ChildFrame { got: odom.child_frame_id.clone(), want: base_frame.to_string() });
    }
    let stamp = odom.header.stamp;
    let stamp_ns = stamp.to_ns().ok_or(OdometryError::Stamp { sec: stamp.sec, nanosec: stamp.nanosec })?;
    let p = odom.pose.pose.position;
    let theta = odom.pose.pose.orientation.yaw().ok_or(OdometryError::NotFinite("pose.orientation"))?;
    let t = odom.twist.twist;
    for (field, value) in
        [("pose.position", p.x + p.y), ("twist.linear.x", t.linear.x), ("twist.angular.z", t.angular.z)]
    {
        if !value.is_finite() {
            return Err(OdometryError::NotFinite(field));
        }
    }
    Ok(RobotState { stamp_ns, pose: [p.x, p.y, theta], control: [t.linear.x, t.angular.z] })
}

/// The newest odometry samples, oldest first, for placing scans in time.
#[derive(Debug, Clone, Default)]
pub struct PoseHistory {
    samples: VecDeque<RobotState>,
}

/// How much history is kept, ns: more than any scan waits (a scan older than 1 s is refused).
const KEPT_NS: u64 = 2_000_000_000;
/// Most samples kept (2 s at 1 kHz).
const MOST: usize = 2000;

impl PoseHistory {
    /// Adds a sample; one not newer than the newest is refused (odometry out of order): false.
    pub fn push(&mut self, s: RobotState) -> bool {
        if self.samples.back().is_some_and(|b| b.stamp_ns >= s.stamp_ns) {
            return false;
        }
        while self.samples.front().is_some_and(|f| s.stamp_ns - f.stamp_ns > KEPT_NS) || self.samples.len() >= MOST {
            self.samples.pop_front();
        }
        self.samples.push_back(s);
        true
    }

    /// The newest sample.
    pub fn newest(&self) -> Option<&RobotState> {
        self.samples.back()
    }

    /// The pose at `stamp_ns`: interpolated between the samples around it (the heading along
    /// the shorter turn), the nearest sample's outside them; `None` without samples.
    pub fn pose_at(&self, stamp_ns: u64) -> Option<[f64; 3]> {
        let after = self.samples.iter().position(|s| s.stamp_ns >= stamp_ns);
        let (a, b) = match after {
            Some(0) => return self.samples.front().map(|s| s.pose),
            None => return self.samples.back().map(|s| s.pose),
            Some(k) => (self.samples.get(k - 1)?, self.samples.get(k)?),
        };
        let f = (stamp_ns - a.stamp_ns) as f64 / (b.stamp_ns - a.stamp_ns) as f64;
        let turn =
            (b.pose[2] - a.pose[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        Some([a.pose[0] + f * (b.pose[0] - a.pose[0]), a.pose[1] + f * (b.pose[1] - a.pose[1]), a.pose[2] + f * turn])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::builtin_interfaces::Time;
    use crate::msg::geometry_msgs::{Quaternion, Twist};

    fn odom(frame: &str, child: &str, yaw: f64) -> Odometry {
        let mut o = Odometry::default();
        o.header.frame_id = frame.into();
        o.header.stamp = Time { sec: 1_700_000_000, nanosec: 5 };
        o.child_frame_id = child.into();
        o.pose.pose.position.x = 2.0;
        o.pose.pose.orientation = Quaternion::from_yaw(yaw);
        o.twist.twist = Twist::planar(0.5, -0.1);
        o
    }

    #[test]
    fn odometry_gives_pose_heading_and_measured_control() {
        let s = robot_state(&odom("map", "base_link", 2.5), "map", "base_link").unwrap();
        assert_eq!(s.stamp_ns, 1_700_000_000_000_000_005);
        assert!((s.pose[2] - 2.5).abs() < 1e-12 && s.pose[0] == 2.0);
        assert_eq!(s.control, [0.5, -0.1]);
    }

    #[test]
    fn odometry_in_other_frames_or_broken_is_refused() {
        assert!(matches!(
            robot_state(&odom("odom", "base_link", 0.0), "map", "base_link"),
            Err(OdometryError::Frame(_))
        ));
        assert!(matches!(
            robot_state(&odom("map", "base_footprint", 0.0), "map", "base_link"),
            Err(OdometryError::ChildFrame { .. })
        ));
        let mut o = odom("map", "base_link", 0.0);
        o.pose.pose.orientation = Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 0.0 };
        assert_eq!(robot_state(&o, "map", "base_link"), Err(OdometryError::NotFinite("pose.orientation")));
        let mut o = odom("map", "base_link", 0.0);
        o.twist.twist.linear.x = f64::NAN;
        assert_eq!(robot_state(&o, "map", "base_link"), Err(OdometryError::NotFinite("twist.linear.x")));
        let mut o = odom("map", "base_link", 0.0);
        o.header.stamp.sec = -1;
        assert!(matches!(robot_state(&o, "map", "base_link"), Err(OdometryError::Stamp { .. })));
    }

    #[test]
    fn a_pose_between_samples_is_interpolated_across_the_turn_seam() {
        let mut h = PoseHistory::default();
        assert_eq!(h.pose_at(5), None);
        h.push(RobotState { stamp_ns: 100, pose: [0.0, 0.0, 3.0], control: [0.0; 2] });
        h.push(RobotState { stamp_ns: 200, pose: [1.0, 2.0, -3.0], control: [0.0; 2] });
        assert!(!h.push(RobotState { stamp_ns: 150, pose: [9.0, 9.0, 0.0], control: [0.0; 2] }), "out of order");
        let p = h.pose_at(150).unwrap();
        assert!((p[0] - 0.5).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12);
        // Half-way from 3.0 to -3.0 the short way round (through pi), not through zero.
        assert!((p[2] - (3.0 + 0.5 * (std::f64::consts::TAU - 6.0))).abs() < 1e-12, "{p:?}");
        assert_eq!(h.pose_at(50).unwrap()[0], 0.0);
        assert_eq!(h.pose_at(500).unwrap()[0], 1.0);
    }
}
