//! The scenario file as written: plain serde data, every unknown key refused, defaults filled
//! in. Nothing here checks a value's domain; `validate.rs` does, one function per section.

use serde::Deserialize;

use super::ScenarioError;
use crate::planner::settings::{PlannerSettings, Weights};

/// A scenario file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Name for reports.
    pub name: String,
    /// The robot.
    pub robot: RobotSpec,
    /// Planner settings (all optional; defaults in `PlannerSettings`).
    #[serde(default)]
    pub planner: PlannerSettings,
    /// Start, goal and reference.
    pub mission: MissionSpec,
    /// Weights of the cost terms (all optional).
    #[serde(default)]
    pub weights: Weights,
    /// Link budget.
    #[serde(default)]
    pub channel: ChannelSpec,
    /// Convex obstacles.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// Wireless sensors.
    #[serde(default)]
    pub sensors: Vec<SensorSpec>,
    /// Edge models.
    #[serde(default)]
    pub models: Vec<ModelSpec>,
    /// The site's lanes, along which movers may turn (default: none).
    #[serde(default)]
    pub lanes: Vec<LaneSpec>,
    /// The channel of the simulated world where it differs from the planner's model (default:
    /// the same).
    #[serde(default)]
    pub truth: TruthSpec,
    /// Seed of the scenario's random numbers (the noise on the obstacle velocities the planner
    /// is told; default 0).
    #[serde(default)]
    pub seed: u64,
}

/// The simulated world's channel as written: overrides of the sensors' path loss that only the
/// closed-loop simulator sees (the planner keeps planning with `[[sensors]]`).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthSpec {
    /// Per-sensor overrides; a sensor not listed has the planner's model as its truth.
    #[serde(default)]
    pub sensors: Vec<TruthSensorSpec>,
}

/// One sensor's true path loss as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthSensorSpec {
    /// Name of the sensor in `[[sensors]]` this overrides.
    pub name: String,
    /// True path loss outside every region (default: the planner's).
    #[serde(default)]
    pub loss: Option<PathLossSpec>,
    /// True regions, replacing the planner's when given (an empty list means none).
    #[serde(default)]
    pub regions: Option<Vec<RegionSpec>>,
}

/// The robot as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// `"unicycle"` or `"ackermann"`.
    pub kinematics: String,
    /// Wheelbase in metres (Ackermann only).
    pub wheelbase: Option<f64>,
    /// Footprint vertices in the body frame (x forward), metres.
    pub footprint: Vec<[f64; 2]>,
    /// Speed range, m/s.
    pub speed: [f64; 2],
    /// Turn-rate range (unicycle, rad/s) or steering range (Ackermann, rad).
    pub turn: [f64; 2],
    /// Largest acceleration, m/s^2.
    pub acceleration: f64,
    /// Largest change of the turn control per second.
    pub turn_rate: f64,
    /// Cruising speed, m/s.
    pub nominal_speed: f64,
    /// The simulated lidar (`[robot.lidar]`; every key optional).
    #[serde(default)]
    pub lidar: super::lidar::LidarFileSpec,
}

/// The mission as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSpec {
    /// Start pose `[x, y, theta]`.
    pub start: [f64; 3],
    /// Goal position `[x, y]`.
    pub goal: [f64; 2],
    /// Distance at which the goal counts as reached, metres (default 0.3).
    #[serde(default = "default_goal_tolerance")]
    pub goal_tolerance: f64,
    /// Intermediate reference waypoints; the reference is start, these, goal (default: none,
    /// the straight line).
    #[serde(default)]
    pub waypoints: Vec<[f64; 2]>,
    /// The scheme to plan with (default `cld`).
    #[serde(default = "default_scheme")]
    pub scheme: String,
}

fn default_goal_tolerance() -> f64 {
    0.3
}

fn default_scheme() -> String {
    "cld".into()
}

/// The link budget as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChannelSpec {
    /// Noise power, dBm (default -70, the paper's).
    pub noise_dbm: f64,
    /// Bandwidth, Hz (default 1e5, the paper's 0.1 MHz).
    pub bandwidth_hz: f64,
    /// Server antennas N, the array gain (default 16, the paper's).
    pub antennas: f64,
}

impl Default for ChannelSpec {
    fn default() -> Self {
        Self { noise_dbm: -70.0, bandwidth_hz: 1e5, antennas: 16.0 }
    }
}

/// A lane as written: the centre line movers drive along, either way.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneSpec {
    /// Name for reports (default `lane<i>`).
    #[serde(default)]
    pub name: String,
    /// The centre line's points, metres: two at least, consecutive ones distinct.
    pub path: Vec<[f64; 2]>,
}

/// An obstacle as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Name for reports (default `obstacle<i>`).
    #[serde(default)]
    pub name: String,
    /// Vertices of a convex polygon, either orientation, metres (its pose at time 0).
    pub vertices: Vec<[f64; 2]>,
    /// How it moves (default: it stands still).
    #[serde(default)]
    pub motion: Option<MotionSpec>,
}

/// How an obstacle moves, as written: either a constant `twist` or a `path` of waypoints driven
/// at `speed`; both wait `start_delay_s` first. `growth` and `velocity_noise` change only what
/// the planner is told, never how the obstacle moves.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    /// A constant twist of the vertex centroid, world frame.
    #[serde(default)]
    pub twist: Option<TwistSpec>,
    /// Waypoints of the vertex centroid after its position at time 0, metres (the obstacle
    /// translates, it does not turn).
    #[serde(default)]
    pub path: Option<Vec<[f64; 2]>>,
    /// Speed along `path`, m/s.
    #[serde(default)]
    pub speed: Option<f64>,
    /// `"back_and_forth"` (default), `"loop"` (back to the start from the last waypoint) or
    /// `"once"` (it stops at the last waypoint and stays there).
    #[serde(default)]
    pub mode: Option<String>,
    /// Seconds standing still before it starts (default 0).
    #[serde(default)]
    pub start_delay_s: f64,
    /// Uncertainty growth the planner is told, metres of clearance per second of look-ahead
    /// (default 0).
    #[serde(default)]
    pub growth: f64,
    /// Standard deviation of the noise on each velocity component the planner is told, m/s
    /// (default 0: the true current velocity).
    #[serde(default)]
    pub velocity_noise: f64,
}

/// A constant twist as written.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwistSpec {
    /// Velocity along x, m/s.
    #[serde(default)]
    pub vx: f64,
    /// Velocity along y, m/s.
    #[serde(default)]
    pub vy: f64,
    /// Yaw rate about the vertex centroid, rad/s.
    #[serde(default)]
    pub yaw_rate: f64,
}

/// Path-loss parameters as written.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathLossSpec {
    /// Gain at 1 m, dB (e.g. -30).
    pub beta_db: f64,
    /// Path-loss exponent (1 to 10).
    pub alpha: f64,
}

/// A region as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// Name for reports.
    #[serde(default)]
    pub name: String,
    /// Simple polygon, metres.
    pub vertices: Vec<[f64; 2]>,
    /// Path loss inside.
    pub loss: PathLossSpec,
    /// Line of sight (default false: a region is usually an NLoS shadow).
    #[serde(default)]
    pub los: bool,
}

/// A sensor as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Name for reports.
    pub name: String,
    /// Position `[x, y]`, metres.
    pub position: [f64; 2],
    /// Transmit power, watts (default 0.02, the paper's).
    #[serde(default = "default_power")]
    pub power_w: f64,
    /// Name of the model it feeds.
    pub model: String,
    /// Path loss outside every region (line of sight).
    pub loss: PathLossSpec,
    /// Regions with their own path loss, first match wins.
    #[serde(default)]
    pub regions: Vec<RegionSpec>,
}

fn default_power() -> f64 {
    0.02
}

/// A model as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// Name (`cnn`, `svm`, ...), referred to by sensors.
    pub name: String,
    /// Scale a of `Psi = a n^-b`.
    pub a: f64,
    /// Exponent b.
    pub b: f64,
    /// Historical samples A (default 100, the paper's).
    #[serde(default = "default_historical")]
    pub historical_samples: f64,
    /// Bits per sample D.
    pub bits_per_sample: f64,
}

fn default_historical() -> f64 {
    100.0
}

impl ScenarioFile {
    /// Parses TOML text.
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))
    }
}
