//! cldnav: a receding-horizon planner for a robot that collects data from wireless sensors on
//! its way (communication-and-learning dual-driven navigation), solved as a sequence of convex
//! conic programs with Clarabel and certified against the true shapes with parry.
//!
//! Floors, bottom up: [`stats`] and [`model`] (pure math), [`problem`] (the conic program and
//! its terms), [`planner`] (MM loop, seeds, guide, verification, schemes), [`scenario`] (the
//! TOML format and the built-in scenes); above them the wings: [`service`] (the daemon over
//! iceoryx2), [`trace`] (MCAP records, reader, replay), [`sim`] (the simulated world, the
//! closed-loop simulator, the demo's robot, the comparison's reports), [`fit`] (models from
//! data) and [`bench`](mod@bench). Nothing below imports upward; `tests/layering.rs` checks it.
#![deny(missing_docs)]

pub mod bench;
pub mod fit;
pub mod model;
pub mod planner;
pub mod problem;
pub mod scenario;
pub mod service;
pub mod sim;
pub mod stats;
pub mod trace;

// What a user of the library meets first: plan one replan from a scenario, read its outcome.
pub use model::geometry::{ConvexPolygon2, Vec2};
pub use model::motion::ObstacleMotion;
pub use planner::limits::LimitError;
pub use planner::mission::{Mission, Robot};
pub use planner::scheme::Scheme;
pub use planner::settings::{Deadline, PlannerSettings, Weights};
pub use planner::{Plan, PlanOutcome, PlanStatus, Planner, RobotState, Snapshot, WarmStart};
pub use scenario::{Scenario, ScenarioError};
