//! The robot's simulated 2D lidar (`[robot.lidar]`): what `sim --perception lidar` and
//! `demo --perception lidar` scan the world with. The planner never reads it; the simulated
//! robot does.
//!
//! The ranges are the simulator's, not the planner's (`planner::limits` is the planner's
//! table): wide enough for any 2D lidar sold, narrow enough that a scan stays a scan the
//! perception crate takes (at most its `MAX_BEAMS`) and a run stays a run (at most 100 scans a
//! second).

use serde::Deserialize;

use super::{invalid, ScenarioError};
use crate::planner::limits::{self, check_magnitude, check_range};

/// Beams per scan.
pub const BEAMS: (usize, usize) = (1, cldnav_perception::MAX_BEAMS);
/// Field of view, radians (up to a full turn).
pub const FIELD_OF_VIEW_RAD: (f64, f64) = (1e-3, std::f64::consts::TAU);
/// Longest range, metres.
pub const MAX_RANGE_M: (f64, f64) = (0.1, 1e3);
/// Range noise (one sigma), metres.
pub const RANGE_NOISE_M: (f64, f64) = (0.0, 1.0);
/// Scans per second.
pub const RATE_HZ: (f64, f64) = (0.1, 100.0);
/// The mounting's heading, radians in magnitude.
pub const MOUNTING_RAD: f64 = 10.0;

/// The simulated lidar, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarSpec {
    /// Beams per scan (default 720).
    pub beams: usize,
    /// Field of view, centred on the sensor's x axis, radians (default a full turn).
    pub field_of_view: f64,
    /// Longest range, metres (default 30).
    pub max_range: f64,
    /// Range noise (one sigma), metres (default 0.01).
    pub range_noise: f64,
    /// Scans per second (default 10: what common 2D lidars give; scans fall between replans).
    pub rate_hz: f64,
    /// The sensor's pose in the robot's frame `[x, y, theta]` (default the robot's origin).
    pub mounting: [f64; 3],
}

impl Default for LidarSpec {
    fn default() -> Self {
        Self {
            beams: 720,
            field_of_view: std::f64::consts::TAU,
            max_range: 30.0,
            range_noise: 0.01,
            rate_hz: 10.0,
            mounting: [0.0; 3],
        }
    }
}

/// `[robot.lidar]` as written: every key optional, the default in [`LidarSpec::default`].
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LidarFileSpec {
    /// Beams per scan.
    pub beams: Option<usize>,
    /// Field of view, radians.
    pub field_of_view: Option<f64>,
    /// Longest range, metres.
    pub max_range: Option<f64>,
    /// Range noise (one sigma), metres.
    pub range_noise: Option<f64>,
    /// Scans per second.
    pub rate_hz: Option<f64>,
    /// The sensor's pose in the robot's frame `[x, y, theta]`.
    pub mounting: Option<[f64; 3]>,
}

impl LidarFileSpec {
    /// The lidar with the file's values over the defaults, each checked against its range.
    pub fn validate(&self) -> Result<LidarSpec, ScenarioError> {
        let d = LidarSpec::default();
        let spec = LidarSpec {
            beams: self.beams.unwrap_or(d.beams),
            field_of_view: self.field_of_view.unwrap_or(d.field_of_view),
            max_range: self.max_range.unwrap_or(d.max_range),
            range_noise: self.range_noise.unwrap_or(d.range_noise),
            rate_hz: self.rate_hz.unwrap_or(d.rate_hz),
            mounting: self.mounting.unwrap_or(d.mounting),
        };
        if !(BEAMS.0..=BEAMS.1).contains(&spec.beams) {
            let (lo, hi, n) = (BEAMS.0, BEAMS.1, spec.beams);
            return Err(invalid("robot.lidar.beams", format!("must be in [{lo}, {hi}], got {n}")));
        }
        check_range("robot.lidar.field_of_view", spec.field_of_view, FIELD_OF_VIEW_RAD)?;
        check_range("robot.lidar.max_range", spec.max_range, MAX_RANGE_M)?;
        check_range("robot.lidar.range_noise", spec.range_noise, RANGE_NOISE_M)?;
        check_range("robot.lidar.rate_hz", spec.rate_hz, RATE_HZ)?;
        let [x, y, theta] = spec.mounting;
        check_magnitude("robot.lidar.mounting", &[x, y], limits::COORDINATE)?;
        check_magnitude("robot.lidar.mounting", &[theta], MOUNTING_RAD)?;
        Ok(spec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_table_is_the_default_lidar() {
        assert_eq!(LidarFileSpec::default().validate().ok(), Some(LidarSpec::default()));
    }

    /// Each key at or beyond its range's ends: the ends are taken, beyond them the field is named.
    #[test]
    fn each_key_is_refused_beyond_its_range_with_its_field() {
        let beams = |n| LidarFileSpec { beams: Some(n), ..LidarFileSpec::default() }.validate();
        assert!(beams(BEAMS.0).is_ok() && beams(BEAMS.1).is_ok());
        for n in [0, BEAMS.1 + 1] {
            assert!(matches!(beams(n), Err(ScenarioError::Invalid { field, .. }) if field == "robot.lidar.beams"));
        }
        type Set = fn(&mut LidarFileSpec, f64);
        let cases: [(&str, (f64, f64), Set); 4] = [
            ("field_of_view", FIELD_OF_VIEW_RAD, |s, v| s.field_of_view = Some(v)),
            ("max_range", MAX_RANGE_M, |s, v| s.max_range = Some(v)),
            ("range_noise", RANGE_NOISE_M, |s, v| s.range_noise = Some(v)),
            ("rate_hz", RATE_HZ, |s, v| s.rate_hz = Some(v)),
        ];
        for (name, (lo, hi), set) in cases {
            let with = |v: f64| {
                let mut s = LidarFileSpec::default();
                set(&mut s, v);
                s.validate()
            };
            assert!(with(lo).is_ok() && with(hi).is_ok(), "{name} at its ends");
            for v in [lo - 1e-3 - lo.abs() * 1e-3, hi * 1.001 + 1e-3, f64::NAN, f64::INFINITY] {
                let field = format!("robot.lidar.{name}");
                assert!(matches!(with(v), Err(ScenarioError::Invalid { field: f, .. }) if f == field), "{name} = {v}");
            }
        }
        let mounted = |m| LidarFileSpec { mounting: Some(m), ..LidarFileSpec::default() }.validate();
        assert!(mounted([0.3, -0.1, 3.1]).is_ok());
        for m in [[f64::NAN, 0.0, 0.0], [0.0, 2e6, 0.0], [0.0, 0.0, 11.0]] {
            assert!(mounted(m).is_err(), "{m:?}");
        }
    }
}
