//! A laser scan as it arrives (ROS `sensor_msgs/LaserScan`'s fields), checked, and its returns
//! as points in the world frame.
//!
//! A scan whose layout cannot be read (no beams, more than [`MAX_BEAMS`], a non-finite angle,
//! an increment of zero or one that spans more than a turn, range limits out of order, a
//! non-finite stamp or sensor pose) is refused with a [`ScanError`] naming the field. A beam
//! whose range is NaN, infinite, negative or outside `[range_min, range_max]` is a beam without a
//! return: it is dropped and counted ([`Returns::no_return`]), as ROS drivers mean it.

use parry2d_f64::math::Vector;
use thiserror::Error;

/// Most beams a scan may have (a 0.01 degree lidar has 36 000).
pub const MAX_BEAMS: usize = 100_000;

/// One scan: the ranges of its beams in order, beam `i` at `angle_min + i angle_increment` in the
/// sensor's frame (counter-clockwise from its x axis), taken at `stamp_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scan<'a> {
    /// Range of each beam, metres.
    pub ranges: &'a [f64],
    /// Angle of the first beam, radians.
    pub angle_min: f64,
    /// Angle between consecutive beams, radians (negative: clockwise scan).
    pub angle_increment: f64,
    /// Shortest range the sensor reports, metres.
    pub range_min: f64,
    /// Longest range the sensor reports, metres.
    pub range_max: f64,
    /// When the scan was taken, seconds (any epoch, the same as the robot's states).
    pub stamp_s: f64,
}

/// Where the sensor is in the world frame at the scan's stamp: the robot's pose composed with
/// the sensor's mounting.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorPose {
    /// Position, metres.
    pub x: f64,
    /// Position, metres.
    pub y: f64,
    /// Heading of the sensor's x axis, radians.
    pub theta: f64,
}

/// Why a scan is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScanError {
    /// The scan has no beams.
    #[error("the scan has no beams")]
    NoBeams,
    /// More beams than [`MAX_BEAMS`].
    #[error("the scan has {0} beams, more than {MAX_BEAMS}")]
    TooManyBeams(usize),
    /// A field is NaN or infinite.
    #[error("scan field `{0}` is not a finite number")]
    NotFinite(&'static str),
    /// The increment is zero, or the beams span more than one turn.
    #[error("scan `angle_increment` {increment} over {beams} beams must be non-zero and span at most one turn")]
    BadIncrement {
        /// The increment, radians.
        increment: f64,
        /// The number of beams.
        beams: usize,
    },
    /// The range limits are not `0 <= range_min < range_max`.
    #[error("scan range limits [{min}, {max}] must satisfy 0 <= range_min < range_max")]
    BadRangeLimits {
        /// `range_min`, metres.
        min: f64,
        /// `range_max`, metres.
        max: f64,
    },
}

/// The returns of a scan, in beam order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Returns {
    /// Each return's point, world frame.
    pub points: Vec<Vector>,
    /// Each return's beam index.
    pub beams: Vec<usize>,
    /// Each return's range, metres.
    pub ranges: Vec<f64>,
    /// Beams without a return (NaN, infinite, negative or out-of-limits ranges).
    pub no_return: usize,
}

impl Scan<'_> {
    /// Refuses a scan whose layout cannot be read (see the module documentation).
    pub fn validate(&self) -> Result<(), ScanError> {
        let n = self.ranges.len();
        if n == 0 {
            return Err(ScanError::NoBeams);
        }
        if n > MAX_BEAMS {
            return Err(ScanError::TooManyBeams(n));
        }
        for (field, v) in [
            ("angle_min", self.angle_min),
            ("angle_increment", self.angle_increment),
            ("range_min", self.range_min),
            ("range_max", self.range_max),
            ("stamp_s", self.stamp_s),
        ] {
            if !v.is_finite() {
                return Err(ScanError::NotFinite(field));
            }
        }
        let span = self.angle_increment.abs() * (n - 1) as f64;
        // A driver that computes the increment as (max - min) / (n - 1) in f32 overshoots a turn
        // by rounding (4.8e-7 rad at 720 beams): a micro-radian is allowed.
        if self.angle_increment == 0.0 && n > 1 || span > std::f64::consts::TAU + 1e-6 {
            return Err(ScanError::BadIncrement { increment: self.angle_increment, beams: n });
        }
        if !(self.range_min >= 0.0 && self.range_min < self.range_max) {
            return Err(ScanError::BadRangeLimits { min: self.range_min, max: self.range_max });
        }
        Ok(())
    }

    /// Whether the beams go all the way round (the last beam is the first's neighbour).
    pub fn full_turn(&self) -> bool {
        let n = self.ranges.len() as f64;
        (self.angle_increment.abs() * n - std::f64::consts::TAU).abs() <= self.angle_increment.abs() * 0.5
    }

    /// The returns in the world frame, from the sensor at `pose`; refused like
    /// [`Scan::validate`], and for a non-finite pose.
    pub fn returns(&self, pose: SensorPose) -> Result<Returns, ScanError> {
        self.validate()?;
        for (field, v) in [("pose.x", pose.x), ("pose.y", pose.y), ("pose.theta", pose.theta)] {
            if !v.is_finite() {
                return Err(ScanError::NotFinite(field));
            }
        }
        let mut out = Returns::default();
        for (i, &r) in self.ranges.iter().enumerate() {
            if !(r.is_finite() && r > 0.0 && r >= self.range_min && r <= self.range_max) {
                out.no_return += 1;
                continue;
            }
            let a = pose.theta + self.angle_min + i as f64 * self.angle_increment;
            out.points.push(Vector::new(pose.x + r * a.cos(), pose.y + r * a.sin()));
            out.beams.push(i);
            out.ranges.push(r);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(ranges: &[f64]) -> Scan<'_> {
        Scan { ranges, angle_min: -1.0, angle_increment: 0.01, range_min: 0.1, range_max: 10.0, stamp_s: 0.0 }
    }

    #[test]
    fn a_bad_layout_is_refused_by_field_and_bad_ranges_are_beams_without_a_return() {
        assert_eq!(scan(&[]).validate(), Err(ScanError::NoBeams));
        let huge = vec![1.0; MAX_BEAMS + 1];
        assert_eq!(scan(&huge).validate(), Err(ScanError::TooManyBeams(MAX_BEAMS + 1)));
        let r = [1.0, 2.0];
        assert_eq!(Scan { angle_min: f64::NAN, ..scan(&r) }.validate(), Err(ScanError::NotFinite("angle_min")));
        assert!(matches!(Scan { angle_increment: 0.0, ..scan(&r) }.validate(), Err(ScanError::BadIncrement { .. })));
        assert!(matches!(Scan { angle_increment: 7.0, ..scan(&r) }.validate(), Err(ScanError::BadIncrement { .. })));
        assert!(matches!(Scan { range_max: 0.05, ..scan(&r) }.validate(), Err(ScanError::BadRangeLimits { .. })));
        let bad_pose = SensorPose { theta: f64::INFINITY, ..SensorPose::default() };
        assert_eq!(scan(&r).returns(bad_pose), Err(ScanError::NotFinite("pose.theta")));
        let ranges = [f64::NAN, f64::INFINITY, -1.0, 0.05, 11.0, 2.0];
        let out = scan(&ranges).returns(SensorPose { x: 1.0, y: 2.0, theta: 1.0 }).unwrap();
        assert_eq!((out.no_return, out.beams.clone()), (5, vec![5]));
        let a: f64 = 1.0 - 1.0 + 5.0 * 0.01;
        assert!((out.points[0] - Vector::new(1.0 + 2.0 * a.cos(), 2.0 + 2.0 * a.sin())).length() < 1e-12);
    }
}
