//! What the planner is asked to do: the robot, the world it knows, and the mission in force.

use super::scheme::Scheme;
use super::settings::{PlannerSettings, Weights};
use crate::model::channel::{LinkBudget, Sensor};
use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::model::kinematics::{ControlLimits, Kinematics};
use crate::model::learning::{DataLedger, LearningModel};

/// The robot: kinematics, footprint and limits.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Robot {
    /// Kinematic model.
    pub kinematics: Kinematics,
    /// Footprint in the body frame, `Z = {z : G z <= g}`.
    pub footprint: ConvexPolygon2,
    /// Control limits.
    pub limits: ControlLimits,
    /// Nominal cruising speed, m/s: the reference is sampled at this speed.
    pub nominal_speed: f64,
}

impl Robot {
    /// `max ||v||` over the footprint's vertices: how far a body point is from the origin.
    pub fn radius(&self) -> f64 {
        self.footprint.radius_about(Vec2::zeros())
    }
}

/// Everything the planner needs besides the state and the obstacles.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Mission {
    /// Name, for reports.
    pub name: String,
    /// The robot.
    pub robot: Robot,
    /// Solver settings.
    pub settings: PlannerSettings,
    /// The scheme in force.
    pub scheme: Scheme,
    /// Weights of the cost terms.
    pub weights: Weights,
    /// The global reference path (waypoints); its last point is the goal.
    #[schemars(with = "Vec<[f64; 2]>")] // nalgebra writes a vector as [x, y]
    pub reference: Vec<Vec2>,
    /// Distance to the goal at which the mission is done, metres.
    pub goal_tolerance: f64,
    /// Link budget.
    pub link: LinkBudget,
    /// Sensors.
    pub sensors: Vec<Sensor>,
    /// Edge models fed by the sensors.
    pub models: Vec<LearningModel>,
}

impl Mission {
    /// A ledger with nothing collected yet, one entry per sensor and per model.
    pub fn empty_ledger(&self) -> DataLedger {
        DataLedger::new(self.sensors.len(), self.models.len())
    }

    /// The goal: the reference's last point.
    pub fn goal(&self) -> Vec2 {
        *self.reference.last().expect("a validated mission has a reference")
    }
}
