//! Scans in: a `sensor_msgs/LaserScan` from the laser frame, placed where the robot was at its
//! stamp, through the perception crate into obstacles.

use cldnav_perception::{Obstacles, Perception, Scan, ScanError, SensorPose, MAX_BEAMS};
use thiserror::Error;

use crate::frames::{check_frame, FrameError};
use crate::msg::sensor_msgs::LaserScan;
use crate::odometry::PoseHistory;

/// Why a scan gave no obstacles.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScanInError {
    /// It comes from another frame than the laser's.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// Its stamp is before the Unix epoch or malformed.
    #[error("scan stamp {sec} s {nanosec} ns is not a time after the Unix epoch")]
    Stamp {
        /// Seconds.
        sec: i32,
        /// Nanoseconds.
        nanosec: u32,
    },
    /// No odometry yet: the scan cannot be placed.
    #[error("no odometry yet: a scan is placed where the robot was when it was taken")]
    NoPose,
    /// Perception refused its layout.
    #[error("scan refused: {0}")]
    Layout(#[from] ScanError),
    /// Its stamp is out of the window.
    #[error(transparent)]
    Window(#[from] crate::stamps::StampError),
}

/// Where the laser sits on the robot: `(x, y, yaw)` in the body frame.
pub type Mounting = [f64; 3];

/// The sensor's world pose for the robot at `robot`.
pub fn sensor_pose(robot: [f64; 3], mounting: Mounting) -> SensorPose {
    let [mx, my, mt] = mounting;
    let (s, c) = robot[2].sin_cos();
    SensorPose { x: robot[0] + c * mx - s * my, y: robot[1] + s * mx + c * my, theta: robot[2] + mt }
}

/// Where the scan is taken from and when it is processed.
pub struct Placing<'a> {
    /// The laser's frame.
    pub laser_frame: &'a str,
    /// The laser's pose on the robot.
    pub mounting: Mounting,
    /// The robot's recent poses.
    pub poses: &'a PoseHistory,
    /// Now, ns since the Unix epoch.
    pub now_ns: u64,
}

/// One scan through perception: its stamp (ns) and what perception made of it.
pub fn perceive(
    perception: &mut Perception,
    scan: &LaserScan,
    at: &Placing<'_>,
) -> Result<(u64, Obstacles), ScanInError> {
    check_frame("scan", &scan.header.frame_id, at.laser_frame)?;
    if scan.ranges.len() > MAX_BEAMS {
        return Err(ScanError::TooManyBeams(scan.ranges.len()).into());
    }
    let stamp = scan.header.stamp;
    let stamp_ns = stamp.to_ns().ok_or(ScanInError::Stamp { sec: stamp.sec, nanosec: stamp.nanosec })?;
    crate::stamps::check("scan", stamp_ns, at.now_ns)?;
    let (mounting, poses) = (at.mounting, at.poses);
    let robot = poses.pose_at(stamp_ns).ok_or(ScanInError::NoPose)?;
    let ranges: Vec<f64> = scan.ranges.iter().map(|&r| f64::from(r)).collect();
    let view = Scan {
        ranges: &ranges,
        angle_min: f64::from(scan.angle_min),
        angle_increment: f64::from(scan.angle_increment),
        range_min: f64::from(scan.range_min),
        range_max: f64::from(scan.range_max),
        stamp_s: stamp_ns as f64 * 1e-9,
    };
    Ok((stamp_ns, perception.process(&view, sensor_pose(robot, mounting))?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::builtin_interfaces::Time;
    use crate::odometry::RobotState;
    use cldnav_perception::PerceptionSettings;

    fn at(poses: &PoseHistory, mounting: Mounting) -> Placing<'_> {
        Placing { laser_frame: "laser", mounting, poses, now_ns: 100_000_000_000 }
    }

    /// A full-turn scan from the origin of a 1 m box whose near face is 2 m ahead.
    fn scan_of_box(frame: &str) -> LaserScan {
        let n = 720;
        let inc = std::f32::consts::TAU / n as f32;
        let ranges = (0..n)
            .map(|i| {
                let a = -std::f32::consts::PI + i as f32 * inc;
                let (s, c) = a.sin_cos();
                if c > 0.0 && (2.0 * s / c).abs() <= 0.5 {
                    2.0 / c
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        let mut scan = LaserScan {
            angle_min: -std::f32::consts::PI,
            angle_increment: inc,
            angle_max: std::f32::consts::PI - inc,
            range_min: 0.05,
            range_max: 30.0,
            ranges,
            ..LaserScan::default()
        };
        scan.header.frame_id = frame.into();
        scan.header.stamp = Time { sec: 100, nanosec: 0 };
        scan
    }

    #[test]
    fn a_scan_is_placed_at_the_robot_pose_of_its_stamp_and_mounting() {
        let mut poses = PoseHistory::default();
        let mut perception = Perception::new(PerceptionSettings::default()).unwrap();
        let scan = scan_of_box("laser");
        assert_eq!(perceive(&mut perception, &scan, &at(&poses, [0.0; 3])), Err(ScanInError::NoPose));
        // The robot at (10, 0) facing +y, the laser 0.5 m ahead of its origin: the box face is
        // 2.5 m ahead of the robot, along +y.
        poses.push(RobotState {
            stamp_ns: 99_000_000_000,
            pose: [10.0, 0.0, std::f64::consts::FRAC_PI_2],
            control: [0.0; 2],
        });
        poses.push(RobotState {
            stamp_ns: 101_000_000_000,
            pose: [10.0, 0.0, std::f64::consts::FRAC_PI_2],
            control: [0.0; 2],
        });
        let (stamp, seen) = perceive(&mut perception, &scan, &at(&poses, [0.5, 0.0, 0.0])).unwrap();
        assert_eq!(stamp, 100_000_000_000);
        assert_eq!(seen.polygons.len(), 1, "{seen:?}");
        let ys: Vec<f64> = seen.polygons[0].iter().map(|v| v[1]).collect();
        let xs: Vec<f64> = seen.polygons[0].iter().map(|v| v[0]).collect();
        let near = ys.iter().copied().fold(f64::INFINITY, f64::min);
        assert!((near - 2.5).abs() < 0.05, "{ys:?}");
        assert!(xs.iter().all(|x| (x - 10.0).abs() < 0.6), "{xs:?}");
    }

    #[test]
    fn a_scan_from_another_frame_is_refused() {
        let mut poses = PoseHistory::default();
        poses.push(RobotState { stamp_ns: 1, pose: [0.0; 3], control: [0.0; 2] });
        let mut perception = Perception::new(PerceptionSettings::default()).unwrap();
        let at = Placing { laser_frame: "laser", mounting: [0.0; 3], poses: &poses, now_ns: 100_000_000_000 };
        let r = perceive(&mut perception, &scan_of_box("base_link"), &at);
        assert!(matches!(r, Err(ScanInError::Frame(_))), "{r:?}");
        let late = Placing { now_ns: 200_000_000_000, ..at };
        let r = perceive(&mut perception, &scan_of_box("laser"), &late);
        assert!(matches!(r, Err(ScanInError::Window(_))), "{r:?}");
    }
}
