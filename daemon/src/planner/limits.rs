//! The range of every number the planner takes, as `(lowest, highest)` with both ends included,
//! and the checks that hold a value to its range. One table, so the documentation
//! (`docs/scenario-format.md`), the scenario files, the wire and the command line cannot drift
//! apart: [`PlannerSettings::validate`](super::settings::PlannerSettings::validate) and
//! [`Mission::validate`](super::mission::Mission::validate) are built from these.
//!
//! The ranges are wide (orders of magnitude beyond any real robot or radio); what they keep out
//! is what the conic programs and the exact models cannot take without losing precision or
//! tripping an assertion (a power-cone exponent of exactly 1, a bound of zero width, an infinite
//! scale).

use crate::model::motion::{MAX_OBSTACLE_GROWTH, MAX_OBSTACLE_SPEED, MAX_OBSTACLE_YAW_RATE};

/// A value outside its range, or one that contradicts another. `field` is the value's dotted
/// path as a scenario file spells it (`planner.d_max`, `sensors[2].power_w`), whichever way the
/// value came in (a file, a control request, a flag, a trace).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct LimitError {
    /// Dotted path of the field.
    pub field: String,
    /// What is wrong, with the range where there is one.
    pub message: String,
}

/// A [`LimitError`] for `field`.
pub fn out_of_limits(field: impl Into<String>, message: impl Into<String>) -> LimitError {
    LimitError { field: field.into(), message: message.into() }
}

/// Any coordinate, length or heading, metres or radians: the wire's bound (the schema crate's
/// `capacity::MAX_COORDINATE`, which `service/wire.rs` tests this against), so whatever the
/// planner takes can be sent.
pub const COORDINATE: f64 = 1e6;
/// Speeds and turn controls (m/s, rad/s or rad), in magnitude.
pub const CONTROL: f64 = 100.0;
/// Acceleration and turn-rate limits, per second.
pub const RATE: (f64, f64) = (1e-3, 1e3);
/// Cruising speed, m/s (at most the maximum speed as well).
pub const NOMINAL_SPEED: (f64, f64) = (1e-3, CONTROL);
/// Ackermann wheelbase, m.
pub const WHEELBASE: (f64, f64) = (1e-2, 100.0);
/// Ackermann steering angles, rad, in magnitude (strictly below).
pub const STEERING_RAD: f64 = 1.5;
/// Steps in the horizon.
pub const HORIZON: (usize, usize) = (1, 200);
/// Step T0, s.
pub const STEP_S: (f64, f64) = (1e-3, 10.0);
/// Window of the progress monitor, s (and at least one step).
pub const STALL_WINDOW_S: (f64, f64) = (1e-2, 1e4);
/// Distances of the planner (d_min, d_max, fixed distance, margins), m.
pub const DISTANCE: f64 = 1e3;
/// MM iteration cap.
pub const MM_ITERATIONS: usize = 1000;
/// Relative tolerances of MM (gap, objective).
pub const TOLERANCE: (f64, f64) = (1e-12, 1e3);
/// Trust region in position, m.
pub const TRUST_POSITION_M: (f64, f64) = (1e-6, 1e3);
/// Trust region in heading, rad.
pub const TRUST_HEADING_RAD: (f64, f64) = (1e-6, 10.0);
/// Most (obstacle, step) pairs per step in the program: up to every obstacle the wire carries
/// (the schema crate's `capacity::MAX_OBSTACLES`, tested against in `service/wire.rs`).
pub const PAIRS_PER_STEP: usize = 64;
/// Obstacles a scenario may list (a site map's racks and walls; the wire carries at most 64 at a
/// time, the nearest). Every replan looks at each once, so the bound keeps that cheap.
pub const SCENARIO_OBSTACLES: usize = 10_000;

/// Most points of a mission's lanes, all lanes together: each replan tests the lanes ahead of
/// every mover in reach against all of them (`model::lanes`).
pub const LANE_POINTS: usize = 4_096;
/// Replan deadline, ms ([`Deadline::Millis`](super::settings::Deadline::Millis)); the top, one
/// minute, is also what [`Deadline::Off`](super::settings::Deadline::Off) budgets a replan
/// with: no robot waits that long, so it binds only on a runaway program.
pub const DEADLINE_MS: (f64, f64) = (0.1, 60_000.0);
/// Penalty on clearance slack.
pub const SLACK_PENALTY: (f64, f64) = (1e-3, 1e9);
/// Goal tolerance, m.
pub const GOAL_TOLERANCE: (f64, f64) = (1e-6, DISTANCE);
/// Noise power, dBm.
pub const NOISE_DBM: (f64, f64) = (-200.0, 30.0);
/// Bandwidth, Hz.
pub const BANDWIDTH_HZ: (f64, f64) = (1.0, 1e10);
/// Server antennas (array gain).
pub const ANTENNAS: (f64, f64) = (1.0, 1e4);
/// Gain at 1 m, dB.
pub const BETA_DB: (f64, f64) = (-200.0, 30.0);
/// Path-loss exponent.
pub const ALPHA: (f64, f64) = (1.0, 10.0);
/// Learning-curve scale a.
pub const CURVE_SCALE: (f64, f64) = (1e-6, 1e3);
/// Learning-curve exponent b: the learning term's power cone has the exponent `1 / (1 + b)`,
/// which must stay clear of 1 (b rounding away) and of 0.
pub const CURVE_EXPONENT: (f64, f64) = (1e-3, 10.0);
/// Historical samples A (at least one: the curve is `a n^-b` from `n = A` on).
pub const HISTORICAL_SAMPLES: (f64, f64) = (1.0, 1e12);
/// Bits per sample D.
pub const BITS_PER_SAMPLE: (f64, f64) = (1.0, 1e12);
/// Speed of a mover along its path, m/s; the norm of a twist's velocity has the same top (the
/// wire's [`MAX_OBSTACLE_SPEED`]).
pub const MOVER_SPEED: (f64, f64) = (1e-3, MAX_OBSTACLE_SPEED);
/// A twist's yaw rate, rad/s, in magnitude (the wire's [`MAX_OBSTACLE_YAW_RATE`]).
pub const MOVER_YAW_RATE: f64 = MAX_OBSTACLE_YAW_RATE;
/// Uncertainty growth the planner is told, m/s (the wire's [`MAX_OBSTACLE_GROWTH`]).
pub const MOVER_GROWTH: (f64, f64) = (0.0, MAX_OBSTACLE_GROWTH);
/// Standard deviation of the noise on a reported velocity component, m/s.
pub const MOVER_VELOCITY_NOISE: (f64, f64) = (0.0, 5.0);
/// Start delay of a mover, s.
pub const MOVER_START_DELAY_S: (f64, f64) = (0.0, 1e6);
/// Shortest leg of a mover's path, m (consecutive waypoints closer than this are refused).
pub const MOVER_LEG_M: f64 = 1e-6;

/// `v` finite and in `[lo, hi]`.
pub fn check_range(field: &str, v: f64, (lo, hi): (f64, f64)) -> Result<(), LimitError> {
    check_finite(field, &[v])?;
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(out_of_limits(field, format!("must be in [{lo:e}, {hi:e}], got {v:e}")))
    }
}

/// Each value finite and within `limit` in magnitude.
pub fn check_magnitude(field: &str, values: &[f64], limit: f64) -> Result<(), LimitError> {
    check_finite(field, values)?;
    match values.iter().find(|v| v.abs() > limit) {
        None => Ok(()),
        Some(v) => Err(out_of_limits(field, format!("must be within {limit:e} in magnitude, got {v:e}"))),
    }
}

/// Each value finite (not NaN, not infinite).
pub fn check_finite(field: &str, values: &[f64]) -> Result<(), LimitError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(out_of_limits(field, "must be a finite number (not NaN or infinite)"))
    }
}

/// A count in `[lo, hi]`.
pub fn check_count(field: &str, n: usize, (lo, hi): (usize, usize)) -> Result<(), LimitError> {
    if n < lo {
        Err(out_of_limits(field, format!("must be at least {lo}")))
    } else if n > hi {
        Err(out_of_limits(field, format!("must be at most {hi}, got {n}")))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_names_the_field_and_the_range() {
        assert_eq!(check_range("a.b", 2.0, (0.0, 1.0)).unwrap_err().to_string(), "a.b: must be in [0e0, 1e0], got 2e0");
        assert!(check_range("a.b", f64::NAN, (0.0, 1.0)).unwrap_err().message.contains("finite"));
        assert!(check_range("a.b", 1.0, (0.0, 1.0)).is_ok(), "both ends included");
        assert_eq!(check_magnitude("p", &[1.0, -3.0], 2.0).unwrap_err().field, "p");
        assert!(check_magnitude("p", &[1.0, f64::INFINITY], 2.0).is_err());
        assert_eq!(check_count("h", 0, HORIZON).unwrap_err().message, "must be at least 1");
        assert_eq!(check_count("h", 201, HORIZON).unwrap_err().message, "must be at most 200, got 201");
        assert!(check_count("h", 200, HORIZON).is_ok());
    }
}
