//! An obstacle's motion on the wire, and the ranges every layer accepts (the one source of
//! truth: the daemon's `model::motion` uses these limits).

use iceoryx2::prelude::*;

/// Largest obstacle speed accepted, m/s (a forklift is about 3, a car in a yard 15).
pub const MAX_OBSTACLE_SPEED: f64 = 30.0;
/// Largest obstacle yaw rate accepted in magnitude, rad/s.
pub const MAX_OBSTACLE_YAW_RATE: f64 = 10.0;
/// Largest uncertainty growth accepted, metres of clearance per second of look-ahead.
pub const MAX_OBSTACLE_GROWTH: f64 = 10.0;

/// How one obstacle moves, valid at its sample's stamp: the velocity of its vertex centroid,
/// its yaw rate about that centroid (both world frame, held constant by the prediction) and the
/// clearance its uncertainty adds per second of look-ahead. All zero: static.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cldnav::MotionWire/1")]
pub struct MotionWire {
    /// Velocity of the vertex centroid along x, m/s.
    pub vx: f64,
    /// Velocity of the vertex centroid along y, m/s.
    pub vy: f64,
    /// Yaw rate about the vertex centroid, rad/s, counter-clockwise positive.
    pub yaw_rate: f64,
    /// Extra clearance per second of look-ahead, m/s, at least 0.
    pub growth: f64,
}

impl MotionWire {
    /// A static, certain obstacle.
    pub const STATIC: Self = Self { vx: 0.0, vy: 0.0, yaw_rate: 0.0, growth: 0.0 };

    /// A motion with velocity `(vx, vy)`, no turn, no growth.
    pub fn velocity(vx: f64, vy: f64) -> Self {
        Self { vx, vy, ..Self::STATIC }
    }
}

/// Why a motion is refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum MotionIssue {
    /// A field is NaN or infinite.
    #[error("`{0}` is not a finite number")]
    NotFinite(&'static str),
    /// The speed `|(vx, vy)|` exceeds [`MAX_OBSTACLE_SPEED`].
    #[error("speed |(vx, vy)| = {0} m/s exceeds {MAX_OBSTACLE_SPEED} m/s")]
    TooFast(f64),
    /// The yaw rate exceeds [`MAX_OBSTACLE_YAW_RATE`] in magnitude.
    #[error("`yaw_rate` {0} rad/s exceeds {MAX_OBSTACLE_YAW_RATE} rad/s in magnitude")]
    YawRateTooLarge(f64),
    /// The growth is negative or above [`MAX_OBSTACLE_GROWTH`].
    #[error("`growth` {0} m/s must lie in [0, {MAX_OBSTACLE_GROWTH}]")]
    GrowthOutOfRange(f64),
}

impl MotionIssue {
    /// The field at fault: `vx`, `vy`, `yaw_rate` or `growth` (`vx` and `vy` together for the
    /// speed: `velocity`).
    pub fn field(&self) -> &'static str {
        match self {
            MotionIssue::NotFinite(f) => f,
            MotionIssue::TooFast(_) => "velocity",
            MotionIssue::YawRateTooLarge(_) => "yaw_rate",
            MotionIssue::GrowthOutOfRange(_) => "growth",
        }
    }
}

/// Checks a motion given by its four numbers: finite, speed at most [`MAX_OBSTACLE_SPEED`],
/// `|yaw_rate|` at most [`MAX_OBSTACLE_YAW_RATE`], growth in `[0, MAX_OBSTACLE_GROWTH]`.
pub fn check_motion(vx: f64, vy: f64, yaw_rate: f64, growth: f64) -> Result<(), MotionIssue> {
    for (name, v) in [("vx", vx), ("vy", vy), ("yaw_rate", yaw_rate), ("growth", growth)] {
        if !v.is_finite() {
            return Err(MotionIssue::NotFinite(name));
        }
    }
    let speed = vx.hypot(vy);
    if speed > MAX_OBSTACLE_SPEED {
        return Err(MotionIssue::TooFast(speed));
    }
    if yaw_rate.abs() > MAX_OBSTACLE_YAW_RATE {
        return Err(MotionIssue::YawRateTooLarge(yaw_rate));
    }
    if !(0.0..=MAX_OBSTACLE_GROWTH).contains(&growth) {
        return Err(MotionIssue::GrowthOutOfRange(growth));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_is_checked_and_named() {
        let f = |m: MotionWire| check_motion(m.vx, m.vy, m.yaw_rate, m.growth).map_err(|e| e.field());
        assert_eq!(f(MotionWire { vx: f64::NAN, ..MotionWire::STATIC }), Err("vx"));
        assert_eq!(f(MotionWire { vy: f64::INFINITY, ..MotionWire::STATIC }), Err("vy"));
        assert_eq!(f(MotionWire { yaw_rate: f64::NAN, ..MotionWire::STATIC }), Err("yaw_rate"));
        assert_eq!(f(MotionWire { growth: f64::NEG_INFINITY, ..MotionWire::STATIC }), Err("growth"));
        assert_eq!(f(MotionWire::velocity(21.3, 21.3)), Err("velocity"));
        assert_eq!(f(MotionWire { yaw_rate: -10.01, ..MotionWire::STATIC }), Err("yaw_rate"));
        assert_eq!(f(MotionWire { growth: -0.01, ..MotionWire::STATIC }), Err("growth"));
        assert_eq!(f(MotionWire { growth: 10.5, ..MotionWire::STATIC }), Err("growth"));
        assert_eq!(f(MotionWire { vx: 30.0, vy: 0.0, yaw_rate: 10.0, growth: 10.0 }), Ok(()));
        assert_eq!(f(MotionWire::STATIC), Ok(()));
    }
}
