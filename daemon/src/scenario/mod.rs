//! The scenario file format (TOML, via serde) and the built-in scenes.
//!
//! A scenario is parsed into the file's serde types (`file.rs`: plain data, every unknown key
//! refused), then validated section by section (`validate.rs`) into a planner [`Mission`] plus
//! the start state, the obstacles and the simulated world's channel. Every error
//! names the field it is about, for example `obstacles[2].vertices: polygon is not convex`.
//! The format is documented field by field in `docs/scenario-format.md`.

use thiserror::Error;

use crate::model::channel::Sensor;
use crate::model::geometry::ConvexPolygon2;
use crate::model::kinematics::State;
use crate::planner::limits::LimitError;
use crate::planner::mission::Mission;
use crate::planner::RobotState;

mod file;
pub mod lidar;
pub mod mover;
mod validate;
mod validate_motion;

use file::ScenarioFile;
use mover::Mover;

/// The built-in scenarios: name and TOML text.
pub const BUILT_IN: &[(&str, &str)] = &[
    ("factory", include_str!("../../scenarios/factory.toml")),
    ("warehouse", include_str!("../../scenarios/warehouse.toml")),
    ("factory-traffic", include_str!("../../scenarios/factory-traffic.toml")),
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

impl From<LimitError> for ScenarioError {
    /// A value outside the planner's limits, with its field.
    fn from(e: LimitError) -> Self {
        ScenarioError::Invalid { field: e.field, message: e.message }
    }
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid { field: field.into(), message: message.into() }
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
    /// How each obstacle moves, same order (`None`: it stands still; `obstacles` holds every
    /// obstacle's shape at time 0).
    pub movers: Vec<Option<Mover>>,
    /// Seed of the scenario's random numbers (the noise on the velocities the planner is told).
    pub seed: u64,
    /// The sensors as the simulated world has them (same order as `mission.sensors`): the
    /// planner's sensors with the `[truth]` overrides applied.
    pub truth_sensors: Vec<Sensor>,
    /// The robot's simulated lidar (`[robot.lidar]`), for the simulator's `--perception lidar`.
    pub lidar: lidar::LidarSpec,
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
    /// The obstacles that do not move, in file order: a site's map.
    pub fn static_obstacles(&self) -> Vec<ConvexPolygon2> {
        self.obstacles.iter().zip(&self.movers).filter(|(_, m)| m.is_none()).map(|(o, _)| o.clone()).collect()
    }

    /// The robot at the mission's start, at rest, at time 0: where a cold replan starts.
    pub fn start_state(&self) -> RobotState {
        RobotState { pose: self.start, control: [0.0, 0.0], time_s: 0.0 }
    }

    /// Loads a built-in scenario by name, or else a TOML file at that path.
    ///
    /// ```
    /// use cldnav::scenario::{load_text, Scenario, ScenarioError};
    ///
    /// let factory = Scenario::load("factory")?;
    /// assert_eq!(factory.start, [1.0, 5.0, 0.0]); // x, y (m), heading (rad)
    /// assert_eq!(factory.obstacles.len(), 8);
    /// assert_eq!(factory.obstacle_names[0], "crate");
    ///
    /// // A path that is no built-in name and no file: `Io`, with the path.
    /// let missing = Scenario::load("no/such/scene.toml");
    /// assert!(matches!(missing, Err(ScenarioError::Io { ref path, .. }) if path == "no/such/scene.toml"));
    ///
    /// // A value out of its domain: `Invalid`, naming the field.
    /// let text = load_text("factory")?.replace(r#"kinematics = "unicycle""#, r#"kinematics = "tank""#);
    /// match Scenario::from_toml(&text) {
    ///     Err(ScenarioError::Invalid { field, message }) => {
    ///         assert_eq!(field, "robot.kinematics");
    ///         assert!(message.contains("tank"), "{message}");
    ///     }
    ///     other => panic!("expected a field error, got {other:?}"),
    /// }
    /// # Ok::<(), ScenarioError>(())
    /// ```
    pub fn load(name_or_path: &str) -> Result<Self, ScenarioError> {
        Self::from_toml(&load_text(name_or_path)?)
    }

    /// Parses and validates TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        ScenarioFile::parse(text)?.validate()
    }
}
