//! The scenario file format (TOML, via serde) and the built-in scenes.
//!
//! A scenario is parsed into [`ScenarioFile`] (plain data, every unknown key refused), then
//! validated into a planner [`Mission`] plus the start state and the obstacles. Every error
//! names the field it is about, for example `obstacles[2].vertices: polygon is not convex`.
//! The format is documented field by field in `docs/scenario-format.md`.

use serde::Deserialize;
use thiserror::Error;

use crate::model::channel::{db_to_linear, dbm_to_watts, LinkBudget, PathLoss, Region, Sensor};
use crate::model::geometry::{separation, ConvexPolygon2, Pose2, Vec2};
use crate::model::kinematics::{ControlLimits, Kinematics, State};
use crate::model::learning::LearningModel;
use crate::planner::mission::{Mission, Robot};
use crate::planner::scheme::Scheme;
use crate::planner::settings::{PlannerSettings, WeightError, Weights};

/// The built-in scenarios: name and TOML text.
pub const BUILT_IN: &[(&str, &str)] = &[
    ("factory", include_str!("../../scenarios/factory.toml")),
    ("warehouse", include_str!("../../scenarios/warehouse.toml")),
];

/// Why a scenario cannot be used.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario {path}")]
    Io {
        /// The path given.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The text is not valid TOML for the format (syntax, a missing field, a wrong type, an
    /// unknown key); the message names the field and the line.
    #[error("scenario is not valid: {0}")]
    Parse(String),
    /// A value is out of its domain.
    #[error("{field}: {message}")]
    Invalid {
        /// Dotted path of the field, e.g. `obstacles[2].vertices`.
        field: String,
        /// What is wrong.
        message: String,
    },
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid { field: field.into(), message: message.into() }
}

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
    /// The channel of the simulated world where it differs from the planner's model (default:
    /// the same).
    #[serde(default)]
    pub truth: TruthSpec,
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

/// An obstacle as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Name for reports (default `obstacle<i>`).
    #[serde(default)]
    pub name: String,
    /// Vertices of a convex polygon, either orientation, metres.
    pub vertices: Vec<[f64; 2]>,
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

/// A validated scenario: the mission, where it starts, and the obstacles.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The mission (robot, settings, reference, sensors, models, weights, scheme).
    pub mission: Mission,
    /// Start pose.
    pub start: State,
    /// Obstacles, world frame.
    pub obstacles: Vec<ConvexPolygon2>,
    /// Obstacle names, same order.
    pub obstacle_names: Vec<String>,
    /// The sensors as the simulated world has them (same order as `mission.sensors`): the
    /// planner's sensors with the `[truth]` overrides applied.
    pub truth_sensors: Vec<Sensor>,
}

fn check_finite(field: &str, values: &[f64]) -> Result<(), ScenarioError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(invalid(field, "must be a finite number (not NaN or infinite)"))
    }
}

fn check_positive(field: &str, v: f64) -> Result<(), ScenarioError> {
    check_finite(field, &[v])?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("must be positive, got {v}")))
    }
}

fn vec2s(field: &str, pts: &[[f64; 2]]) -> Result<Vec<Vec2>, ScenarioError> {
    for (i, p) in pts.iter().enumerate() {
        check_finite(&format!("{field}[{i}]"), p)?;
    }
    Ok(pts.iter().map(|p| Vec2::new(p[0], p[1])).collect())
}

fn polygon(field: &str, pts: &[[f64; 2]]) -> Result<ConvexPolygon2, ScenarioError> {
    let v = vec2s(field, pts)?;
    ConvexPolygon2::new(&v).map_err(|e| invalid(field, e.to_string()))
}

fn path_loss(field: &str, spec: &PathLossSpec) -> Result<PathLoss, ScenarioError> {
    check_finite(&format!("{field}.beta_db"), &[spec.beta_db])?;
    check_finite(&format!("{field}.alpha"), &[spec.alpha])?;
    if !(1.0..=10.0).contains(&spec.alpha) {
        return Err(invalid(
            format!("{field}.alpha"),
            format!("path-loss exponent must be in [1, 10], got {}", spec.alpha),
        ));
    }
    Ok(PathLoss { beta: db_to_linear(spec.beta_db), alpha: spec.alpha })
}

fn validate_settings(p: &PlannerSettings) -> Result<(), ScenarioError> {
    if p.horizon == 0 {
        return Err(invalid("planner.horizon", "must be at least 1"));
    }
    if p.horizon > 200 {
        return Err(invalid("planner.horizon", format!("must be at most 200, got {}", p.horizon)));
    }
    check_positive("planner.step_s", p.step_s)?;
    check_finite("planner.d_min", &[p.d_min])?;
    if p.d_min < 0.0 {
        return Err(invalid("planner.d_min", "must be >= 0"));
    }
    check_finite("planner.d_max", &[p.d_max])?;
    if p.d_max < p.d_min {
        return Err(invalid("planner.d_max", format!("must be >= d_min ({})", p.d_min)));
    }
    check_finite("planner.fixed_distance", &[p.fixed_distance])?;
    if p.fixed_distance < p.d_min {
        return Err(invalid("planner.fixed_distance", format!("must be >= d_min ({})", p.d_min)));
    }
    check_finite("planner.pmm_margin", &[p.pmm_margin])?;
    if p.pmm_margin < 0.0 {
        return Err(invalid("planner.pmm_margin", "must be >= 0"));
    }
    if p.max_mm_iterations == 0 {
        return Err(invalid("planner.max_mm_iterations", "must be at least 1"));
    }
    for (f, v) in [
        ("planner.gap_tolerance", p.gap_tolerance),
        ("planner.objective_tolerance", p.objective_tolerance),
        ("planner.trust_position_m", p.trust_position_m),
        ("planner.trust_heading_rad", p.trust_heading_rad),
        ("planner.slack_penalty", p.slack_penalty),
    ] {
        check_positive(f, v)?;
    }
    for (f, v) in [("planner.guide_margin", p.guide_margin), ("planner.prune_margin", p.prune_margin)] {
        check_finite(f, &[v])?;
        if v < 0.0 {
            return Err(invalid(f, "must be >= 0"));
        }
    }
    Ok(())
}

fn validate_weights(w: &Weights) -> Result<(), ScenarioError> {
    w.validate().map_err(|e| match e {
        WeightError::OutOfRange { name, .. } => invalid(format!("weights.{name}"), e.to_string()),
        WeightError::Unknown(name) => invalid(format!("weights.{name}"), "unknown weight"),
    })
}

impl ScenarioFile {
    /// Parses TOML text.
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))
    }

    /// Validates every field and builds the scenario.
    pub fn validate(&self) -> Result<Scenario, ScenarioError> {
        let r = &self.robot;
        let kinematics = match r.kinematics.as_str() {
            "unicycle" => Kinematics::Unicycle,
            "ackermann" => {
                let l = r.wheelbase.ok_or_else(|| invalid("robot.wheelbase", "required for ackermann kinematics"))?;
                check_positive("robot.wheelbase", l)?;
                Kinematics::Ackermann { wheelbase: l }
            }
            other => {
                return Err(invalid(
                    "robot.kinematics",
                    format!("must be \"unicycle\" or \"ackermann\", got \"{other}\""),
                ))
            }
        };
        let footprint = polygon("robot.footprint", &r.footprint)?;
        if !footprint.contains(Vec2::zeros()) {
            return Err(invalid("robot.footprint", "must contain the body origin (0, 0)"));
        }
        check_finite("robot.speed", &r.speed)?;
        check_finite("robot.turn", &r.turn)?;
        if r.speed[0] > r.speed[1] {
            return Err(invalid("robot.speed", "minimum above maximum"));
        }
        if r.speed[1] <= 0.0 {
            return Err(invalid("robot.speed", "maximum speed must be positive"));
        }
        if r.turn[0] >= r.turn[1] {
            return Err(invalid("robot.turn", "minimum must be below maximum"));
        }
        if matches!(kinematics, Kinematics::Ackermann { .. }) && r.turn.iter().any(|t| t.abs() >= 1.5) {
            return Err(invalid("robot.turn", "steering angles must be within (-1.5, 1.5) rad"));
        }
        check_positive("robot.acceleration", r.acceleration)?;
        check_positive("robot.turn_rate", r.turn_rate)?;
        check_positive("robot.nominal_speed", r.nominal_speed)?;
        if r.nominal_speed > r.speed[1] {
            return Err(invalid("robot.nominal_speed", format!("above the maximum speed {}", r.speed[1])));
        }
        let robot = Robot {
            kinematics,
            footprint,
            limits: ControlLimits {
                min: [r.speed[0], r.turn[0]],
                max: [r.speed[1], r.turn[1]],
                rate: [r.acceleration, r.turn_rate],
            },
            nominal_speed: r.nominal_speed,
        };
        validate_settings(&self.planner)?;
        validate_weights(&self.weights)?;

        let mi = &self.mission;
        check_finite("mission.start", &mi.start)?;
        check_finite("mission.goal", &mi.goal)?;
        check_positive("mission.goal_tolerance", mi.goal_tolerance)?;
        let scheme = Scheme::parse(&mi.scheme).ok_or_else(|| {
            invalid(
                "mission.scheme",
                format!("unknown scheme \"{}\" (pmm-commu, obca, rda, rda-commu, cld)", mi.scheme),
            )
        })?;
        let mut reference = vec![Vec2::new(mi.start[0], mi.start[1])];
        reference.extend(vec2s("mission.waypoints", &mi.waypoints)?);
        reference.push(Vec2::new(mi.goal[0], mi.goal[1]));
        if (reference[0] - reference[reference.len() - 1]).norm() < 1e-9 && reference.len() == 2 {
            return Err(invalid("mission.goal", "goal equals the start"));
        }

        let c = &self.channel;
        check_finite("channel.noise_dbm", &[c.noise_dbm])?;
        check_positive("channel.bandwidth_hz", c.bandwidth_hz)?;
        check_positive("channel.antennas", c.antennas)?;
        let link =
            LinkBudget { noise_w: dbm_to_watts(c.noise_dbm), bandwidth_hz: c.bandwidth_hz, array_gain: c.antennas };

        let mut obstacles = Vec::with_capacity(self.obstacles.len());
        let mut obstacle_names = Vec::with_capacity(self.obstacles.len());
        for (i, o) in self.obstacles.iter().enumerate() {
            obstacles.push(polygon(&format!("obstacles[{i}].vertices"), &o.vertices)?);
            obstacle_names.push(if o.name.is_empty() { format!("obstacle{i}") } else { o.name.clone() });
        }
        let start_pose = Pose2::new(mi.start[0], mi.start[1], mi.start[2]);
        for (i, o) in obstacles.iter().enumerate() {
            let d = separation(&robot.footprint, start_pose, o).distance;
            if d <= 0.0 {
                return Err(invalid(
                    "mission.start",
                    format!("robot footprint at the start collides with obstacles[{i}] ({})", obstacle_names[i]),
                ));
            }
        }
        let goal = Vec2::new(mi.goal[0], mi.goal[1]);
        if let Some(i) = obstacles.iter().position(|o| o.contains(goal)) {
            return Err(invalid("mission.goal", format!("inside obstacles[{i}] ({})", obstacle_names[i])));
        }

        let mut models = Vec::with_capacity(self.models.len());
        for (i, m) in self.models.iter().enumerate() {
            let f = format!("models[{i}]");
            if self.models[..i].iter().any(|p| p.name == m.name) {
                return Err(invalid(format!("{f}.name"), format!("duplicate model name \"{}\"", m.name)));
            }
            check_positive(&format!("{f}.a"), m.a)?;
            check_positive(&format!("{f}.b"), m.b)?;
            check_positive(&format!("{f}.historical_samples"), m.historical_samples)?;
            check_positive(&format!("{f}.bits_per_sample"), m.bits_per_sample)?;
            models.push(LearningModel {
                name: m.name.clone(),
                a: m.a,
                b: m.b,
                historical_samples: m.historical_samples,
                bits_per_sample: m.bits_per_sample,
            });
        }
        let mut sensors = Vec::with_capacity(self.sensors.len());
        for (i, s) in self.sensors.iter().enumerate() {
            let f = format!("sensors[{i}]");
            check_finite(&format!("{f}.position"), &s.position)?;
            let position = Vec2::new(s.position[0], s.position[1]);
            if let Some(j) = obstacles.iter().position(|o| o.contains(position)) {
                return Err(invalid(format!("{f}.position"), format!("inside obstacles[{j}] ({})", obstacle_names[j])));
            }
            check_positive(&format!("{f}.power_w"), s.power_w)?;
            let model = self.models.iter().position(|m| m.name == s.model).ok_or_else(|| {
                invalid(format!("{f}.model"), format!("no model named \"{}\" in [[models]]", s.model))
            })?;
            let default_loss = path_loss(&format!("{f}.loss"), &s.loss)?;
            let regions = regions(&format!("{f}.regions"), &s.regions)?;
            sensors.push(Sensor { name: s.name.clone(), position, power_w: s.power_w, model, default_loss, regions });
        }

        let truth_sensors = self.truth_sensors(&sensors)?;

        let mission = Mission {
            name: self.name.clone(),
            robot,
            settings: self.planner.clone(),
            scheme,
            weights: self.weights,
            reference,
            goal_tolerance: mi.goal_tolerance,
            link,
            sensors,
            models,
        };
        Ok(Scenario { mission, start: mi.start, obstacles, obstacle_names, truth_sensors })
    }

    /// The planner's sensors with the `[truth]` overrides applied.
    fn truth_sensors(&self, sensors: &[Sensor]) -> Result<Vec<Sensor>, ScenarioError> {
        let mut truth = sensors.to_vec();
        for (i, t) in self.truth.sensors.iter().enumerate() {
            let f = format!("truth.sensors[{i}]");
            let k = sensors.iter().position(|s| s.name == t.name).ok_or_else(|| {
                invalid(format!("{f}.name"), format!("no sensor named \"{}\" in [[sensors]]", t.name))
            })?;
            if self.truth.sensors[..i].iter().any(|p| p.name == t.name) {
                return Err(invalid(format!("{f}.name"), format!("sensor \"{}\" overridden twice", t.name)));
            }
            if t.loss.is_none() && t.regions.is_none() {
                return Err(invalid(f, "gives neither loss nor regions: nothing to override"));
            }
            if let Some(loss) = &t.loss {
                truth[k].default_loss = path_loss(&format!("{f}.loss"), loss)?;
            }
            if let Some(specs) = &t.regions {
                truth[k].regions = regions(&format!("{f}.regions"), specs)?;
            }
        }
        Ok(truth)
    }
}

/// Validates a sensor's regions; `field` is the dotted path of the list.
fn regions(field: &str, specs: &[RegionSpec]) -> Result<Vec<Region>, ScenarioError> {
    let mut regions = Vec::with_capacity(specs.len());
    for (j, r) in specs.iter().enumerate() {
        let rf = format!("{field}[{j}]");
        let vertices = vec2s(&format!("{rf}.vertices"), &r.vertices)?;
        if vertices.len() < 3 {
            return Err(invalid(format!("{rf}.vertices"), "a region needs at least 3 vertices"));
        }
        let name = if r.name.is_empty() { format!("region{j}") } else { r.name.clone() };
        let loss = path_loss(&format!("{rf}.loss"), &r.loss)?;
        regions.push(
            Region::new(name, vertices, loss, r.los).map_err(|e| invalid(format!("{rf}.vertices"), e.to_string()))?,
        );
    }
    Ok(regions)
}

/// The TOML text of a built-in scenario by name, or else of the file at that path.
pub fn load_text(name_or_path: &str) -> Result<String, ScenarioError> {
    match BUILT_IN.iter().find(|(n, _)| *n == name_or_path) {
        Some((_, text)) => Ok(text.to_string()),
        None => std::fs::read_to_string(name_or_path)
            .map_err(|source| ScenarioError::Io { path: name_or_path.to_string(), source }),
    }
}

impl Scenario {
    /// Loads a built-in scenario by name, or else a TOML file at that path.
    pub fn load(name_or_path: &str) -> Result<Self, ScenarioError> {
        Self::from_toml(&load_text(name_or_path)?)
    }

    /// Parses and validates TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        ScenarioFile::parse(text)?.validate()
    }
}
