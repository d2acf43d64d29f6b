//! The range of every number a scenario gives, as `(lowest, highest)`, both ends included. One
//! table, so the documentation and the checks cannot drift apart.

/// Any coordinate, length or heading of the file, metres or radians: the wire's bound
/// (`cldnav_schema::capacity::MAX_COORDINATE`), so a scene the daemon loads can be sent back.
pub const COORDINATE: f64 = cldnav_schema::capacity::MAX_COORDINATE;
/// Speeds and turn controls (m/s, rad/s or rad), in magnitude.
pub const CONTROL: f64 = 100.0;
/// Acceleration and turn-rate limits, per second.
pub const RATE: (f64, f64) = (1e-3, 1e3);
/// Cruising speed, m/s (at most the maximum speed as well).
pub const NOMINAL_SPEED: (f64, f64) = (1e-3, CONTROL);
/// Ackermann wheelbase, m.
pub const WHEELBASE: (f64, f64) = (1e-2, 100.0);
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
/// Most (obstacle, step) pairs per step in the program: up to every obstacle the wire carries.
pub const PAIRS_PER_STEP: usize = cldnav_schema::capacity::MAX_OBSTACLES;
/// Replan deadline, ms.
pub const DEADLINE_MS: (f64, f64) = (0.1, crate::planner::settings::MAX_DEADLINE_MS);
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
/// wire's `model::motion::MAX_OBSTACLE_SPEED`).
pub const MOVER_SPEED: (f64, f64) = (1e-3, crate::model::motion::MAX_OBSTACLE_SPEED);
/// A twist's yaw rate, rad/s, in magnitude (the wire's `model::motion::MAX_OBSTACLE_YAW_RATE`).
pub const MOVER_YAW_RATE: f64 = crate::model::motion::MAX_OBSTACLE_YAW_RATE;
/// Uncertainty growth the planner is told, m/s (the wire's `model::motion::MAX_OBSTACLE_GROWTH`).
pub const MOVER_GROWTH: (f64, f64) = (0.0, crate::model::motion::MAX_OBSTACLE_GROWTH);
/// Standard deviation of the noise on a reported velocity component, m/s.
pub const MOVER_VELOCITY_NOISE: (f64, f64) = (0.0, 5.0);
/// Start delay of a mover, s.
pub const MOVER_START_DELAY_S: (f64, f64) = (0.0, 1e6);
/// Shortest leg of a mover's path, m (consecutive waypoints closer than this are refused).
pub const MOVER_LEG_M: f64 = 1e-6;
