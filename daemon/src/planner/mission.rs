//! What the planner is asked to do: the robot, the world it knows, and the mission in force.

use super::limits::{self, check_magnitude, check_range, out_of_limits, LimitError};
use super::scheme::Scheme;
use super::settings::{PlannerSettings, Weights};
use crate::model::channel::{db_to_linear, dbm_to_watts, power_in_range, LinkBudget, PathLoss, Sensor, POWER_RANGE_W};
use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::model::kinematics::{ControlLimits, Kinematics};
use crate::model::lanes::Lane;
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

    /// Checks the robot against [`limits`]: wheelbase, speed and turn ranges (each minimum at
    /// most its maximum, a positive top speed, Ackermann steering within 1.5 rad), rates, the
    /// cruising speed (at most the top speed), and a footprint within the coordinate bound that
    /// contains the body origin. The footprint's convexity is checked when it is built.
    pub fn validate(&self) -> Result<(), LimitError> {
        if let Kinematics::Ackermann { wheelbase } = self.kinematics {
            check_range("robot.wheelbase", wheelbase, limits::WHEELBASE)?;
        }
        for (i, v) in self.footprint.vertices().iter().enumerate() {
            check_magnitude(&format!("robot.footprint[{i}]"), &[v.x, v.y], limits::COORDINATE)?;
        }
        if !self.footprint.contains(Vec2::zeros()) {
            return Err(out_of_limits("robot.footprint", "must contain the body origin (0, 0)"));
        }
        let l = &self.limits;
        check_magnitude("robot.speed", &[l.min[0], l.max[0]], limits::CONTROL)?;
        check_magnitude("robot.turn", &[l.min[1], l.max[1]], limits::CONTROL)?;
        if l.min[0] > l.max[0] {
            return Err(out_of_limits("robot.speed", "minimum above maximum"));
        }
        if l.max[0] <= 0.0 {
            return Err(out_of_limits("robot.speed", "maximum speed must be positive"));
        }
        if l.min[1] >= l.max[1] {
            return Err(out_of_limits("robot.turn", "minimum must be below maximum"));
        }
        let steering = limits::STEERING_RAD;
        if matches!(self.kinematics, Kinematics::Ackermann { .. })
            && (l.min[1].abs() >= steering || l.max[1].abs() >= steering)
        {
            return Err(out_of_limits(
                "robot.turn",
                format!("steering angles must be within (-{steering}, {steering}) rad"),
            ));
        }
        check_range("robot.acceleration", l.rate[0], limits::RATE)?;
        check_range("robot.turn_rate", l.rate[1], limits::RATE)?;
        check_range("robot.nominal_speed", self.nominal_speed, limits::NOMINAL_SPEED)?;
        if self.nominal_speed > l.max[0] {
            return Err(out_of_limits("robot.nominal_speed", format!("above the maximum speed {}", l.max[0])));
        }
        Ok(())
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
    /// The site's lanes, along which movers may turn (`model::lanes`; absent in traces written
    /// before them, and while there are none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lanes: Vec<Lane>,
}

impl Mission {
    /// The true spectral efficiency of every sensor at the states `s_1..s_H` of `states`,
    /// `[sensor][step]`, bit/s/Hz (what a plan's `rates` hold).
    pub fn rates_along(&self, states: &[crate::model::kinematics::State]) -> Vec<Vec<f64>> {
        let at = |s: &Sensor| {
            states.iter().skip(1).map(|x| s.rate(crate::model::kinematics::position(x), &self.link)).collect()
        };
        self.sensors.iter().map(at).collect()
    }

    /// Checks the whole mission against [`limits`], with the scenario file's field names: the
    /// robot, the settings, the weights, the reference and goal tolerance, the link budget, the
    /// models and the sensors ([`Mission::validate_reference`] and the functions beside it).
    /// A scenario file calls the same pieces section by section; a mission from elsewhere (one
    /// read back from a trace, which `trace replay` hands the planner) calls this.
    pub fn validate(&self) -> Result<(), LimitError> {
        self.robot.validate()?;
        self.settings.validate()?;
        self.weights.validate()?;
        self.validate_reference()?;
        validate_link(&self.link)?;
        for (i, m) in self.models.iter().enumerate() {
            validate_model(&format!("models[{i}]"), m)?;
        }
        for (i, s) in self.sensors.iter().enumerate() {
            validate_sensor(&format!("sensors[{i}]"), s, self.models.len())?;
        }
        validate_lanes(&self.lanes)
    }

    /// The reference (a start and a goal at least, every point within the coordinate bound)
    /// and the goal tolerance.
    pub fn validate_reference(&self) -> Result<(), LimitError> {
        if self.reference.len() < 2 {
            return Err(out_of_limits("mission.waypoints", "a reference needs a start and a goal"));
        }
        for (i, p) in self.reference.iter().enumerate() {
            check_magnitude(&format!("mission.reference[{i}]"), &[p.x, p.y], limits::COORDINATE)?;
        }
        check_range("mission.goal_tolerance", self.goal_tolerance, limits::GOAL_TOLERANCE)
    }

    /// A ledger with nothing collected yet, one entry per sensor and per model.
    pub fn empty_ledger(&self) -> DataLedger {
        DataLedger::new(self.sensors.len(), self.models.len())
    }

    /// The goal: the reference's last point.
    pub fn goal(&self) -> Vec2 {
        *self.reference.last().expect("a validated mission has a reference")
    }
}

/// The lanes: at most [`limits::LANE_POINTS`] points in all (what bounds the walk of
/// `model::lanes` per mover), each lane with two at least, within the coordinate bound,
/// consecutive ones distinct.
pub fn validate_lanes(lanes: &[Lane]) -> Result<(), LimitError> {
    let points = lanes.iter().map(|l| l.path.len()).sum();
    limits::check_count("lanes (points in all)", points, (0, limits::LANE_POINTS))?;
    for (i, lane) in lanes.iter().enumerate() {
        let field = format!("lanes[{i}].path");
        if lane.path.len() < 2 {
            return Err(out_of_limits(&field, "a lane needs two points at least"));
        }
        for (j, p) in lane.path.iter().enumerate() {
            check_magnitude(&format!("{field}[{j}]"), &[p.x, p.y], limits::COORDINATE)?;
        }
        if lane.path.windows(2).any(|w| w[0] == w[1]) {
            return Err(out_of_limits(&field, "two consecutive points are the same"));
        }
    }
    Ok(())
}

/// The link budget: noise power (the dBm range, in watts), bandwidth and antennas.
pub fn validate_link(link: &LinkBudget) -> Result<(), LimitError> {
    let (lo, hi) = limits::NOISE_DBM;
    check_range("channel.noise_dbm (as watts)", link.noise_w, (dbm_to_watts(lo), dbm_to_watts(hi)))?;
    check_range("channel.bandwidth_hz", link.bandwidth_hz, limits::BANDWIDTH_HZ)?;
    check_range("channel.antennas", link.array_gain, limits::ANTENNAS)
}

/// One learning model (`field` is its path, `models[i]`): the curve's scale and exponent, the
/// historical samples and the bits per sample.
pub fn validate_model(field: &str, m: &LearningModel) -> Result<(), LimitError> {
    check_range(&format!("{field}.a"), m.a, limits::CURVE_SCALE)?;
    check_range(&format!("{field}.b"), m.b, limits::CURVE_EXPONENT)?;
    check_range(&format!("{field}.historical_samples"), m.historical_samples, limits::HISTORICAL_SAMPLES)?;
    check_range(&format!("{field}.bits_per_sample"), m.bits_per_sample, limits::BITS_PER_SAMPLE)
}

/// A path loss (`field` is its path, `sensors[i].loss`): the gain at 1 m (the dB range, as a
/// gain) and the exponent.
pub fn validate_path_loss(field: &str, loss: &PathLoss) -> Result<(), LimitError> {
    let (lo, hi) = limits::BETA_DB;
    check_range(&format!("{field}.beta_db (as a gain)"), loss.beta, (db_to_linear(lo), db_to_linear(hi)))?;
    check_range(&format!("{field}.alpha"), loss.alpha, limits::ALPHA)
}

/// The transmit power of a sensor, in [`POWER_RANGE_W`].
pub fn validate_power(field: &str, power_w: f64) -> Result<(), LimitError> {
    if power_in_range(power_w) {
        Ok(())
    } else {
        let (lo, hi) = POWER_RANGE_W;
        Err(out_of_limits(field, format!("must be in [{lo:e}, {hi}] W, got {power_w:e}")))
    }
}

/// One sensor (`field` is its path, `sensors[i]`) of a mission with `models` models: position,
/// power, the model it feeds, its path loss and its regions' losses.
pub fn validate_sensor(field: &str, s: &Sensor, models: usize) -> Result<(), LimitError> {
    check_magnitude(&format!("{field}.position"), &[s.position.x, s.position.y], limits::COORDINATE)?;
    validate_power(&format!("{field}.power_w"), s.power_w)?;
    if s.model >= models {
        return Err(out_of_limits(format!("{field}.model"), format!("model index {} but {models} models", s.model)));
    }
    validate_path_loss(&format!("{field}.loss"), &s.default_loss)?;
    for (j, r) in s.regions.iter().enumerate() {
        validate_path_loss(&format!("{field}.regions[{j}].loss"), &r.loss)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mission that did not come from a file (one read back from a trace) is held to the
    /// same limits, with the file's field names.
    #[test]
    fn missions_from_elsewhere_are_checked_alike() {
        let sc = crate::scenario::Scenario::load("factory").expect("factory");
        assert!(sc.mission.validate().is_ok());
        let field = |m: &Mission| m.validate().unwrap_err().field;
        let mut m = sc.mission.clone();
        m.models[1].b = 5e-324;
        assert_eq!(field(&m), "models[1].b");
        let mut m = sc.mission.clone();
        m.sensors[0].model = 7;
        assert_eq!(field(&m), "sensors[0].model");
        let mut m = sc.mission.clone();
        m.link.noise_w = 0.0;
        assert_eq!(field(&m), "channel.noise_dbm (as watts)");
        let mut m = sc.mission.clone();
        m.weights.rate = f64::NAN;
        assert_eq!(field(&m), "weights.rate");
        let mut m = sc.mission.clone();
        m.settings.deadline = crate::planner::settings::Deadline::Millis(0.0);
        assert_eq!(field(&m), "planner.deadline_ms");
        let mut m = sc.mission.clone();
        m.lanes = vec![Lane { name: "aisle".into(), path: vec![Vec2::new(0.0, 5.0)] }];
        assert_eq!(field(&m), "lanes[0].path");
        let mut m = sc.mission;
        m.robot.nominal_speed = 50.0;
        assert_eq!(field(&m), "robot.nominal_speed");
    }
}
