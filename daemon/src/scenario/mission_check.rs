//! Missions that did not come from a scenario file (one read back from a trace, which `trace
//! replay` hands the planner) held to the same ranges as a file's, with the file's field names.

use super::ranges;
use super::validate::{check_magnitude, check_range, planner, weights};
use super::{invalid, ScenarioError};
use crate::model::channel::{db_to_linear, dbm_to_watts, power_in_range, PathLoss, POWER_RANGE_W};
use crate::model::geometry::Vec2;
use crate::model::kinematics::Kinematics;
use crate::planner::mission::Mission;

/// Checks a planner [`Mission`] that did not come from a scenario file (one read back from a
/// trace, which `trace replay` hands the planner) against the same ranges, with the scenario
/// file's field names. Polygons and regions check themselves when they are decoded.
pub fn check_mission(m: &Mission) -> Result<(), ScenarioError> {
    let r = &m.robot;
    let l = &r.limits;
    check_magnitude("robot.speed", &[l.min[0], l.max[0]], ranges::CONTROL)?;
    check_magnitude("robot.turn", &[l.min[1], l.max[1]], ranges::CONTROL)?;
    if l.min[0] > l.max[0] || l.max[0] <= 0.0 {
        return Err(invalid("robot.speed", "minimum above maximum, or no positive maximum"));
    }
    if l.min[1] >= l.max[1] {
        return Err(invalid("robot.turn", "minimum must be below maximum"));
    }
    check_range("robot.acceleration", l.rate[0], ranges::RATE)?;
    check_range("robot.turn_rate", l.rate[1], ranges::RATE)?;
    check_range("robot.nominal_speed", r.nominal_speed, (ranges::NOMINAL_SPEED.0, l.max[0]))?;
    if let Kinematics::Ackermann { wheelbase } = r.kinematics {
        check_range("robot.wheelbase", wheelbase, ranges::WHEELBASE)?;
        if l.min[1].abs() >= 1.5 || l.max[1].abs() >= 1.5 {
            return Err(invalid("robot.turn", "steering angles must be within (-1.5, 1.5) rad"));
        }
    }
    for (i, v) in r.footprint.vertices().iter().enumerate() {
        check_magnitude(&format!("robot.footprint[{i}]"), &[v.x, v.y], ranges::COORDINATE)?;
    }
    if !r.footprint.contains(Vec2::zeros()) {
        return Err(invalid("robot.footprint", "must contain the body origin (0, 0)"));
    }
    planner(&m.settings)?;
    weights(&m.weights)?;
    if m.reference.len() < 2 {
        return Err(invalid("mission.waypoints", "a reference needs a start and a goal"));
    }
    for (i, p) in m.reference.iter().enumerate() {
        check_magnitude(&format!("mission.reference[{i}]"), &[p.x, p.y], ranges::COORDINATE)?;
    }
    check_range("mission.goal_tolerance", m.goal_tolerance, ranges::GOAL_TOLERANCE)?;
    let watts = |(lo, hi): (f64, f64)| (dbm_to_watts(lo), dbm_to_watts(hi));
    check_range("channel.noise_dbm (as watts)", m.link.noise_w, watts(ranges::NOISE_DBM))?;
    check_range("channel.bandwidth_hz", m.link.bandwidth_hz, ranges::BANDWIDTH_HZ)?;
    check_range("channel.antennas", m.link.array_gain, ranges::ANTENNAS)?;
    for (i, md) in m.models.iter().enumerate() {
        let f = format!("models[{i}]");
        check_range(&format!("{f}.a"), md.a, ranges::CURVE_SCALE)?;
        check_range(&format!("{f}.b"), md.b, ranges::CURVE_EXPONENT)?;
        check_range(&format!("{f}.historical_samples"), md.historical_samples, ranges::HISTORICAL_SAMPLES)?;
        check_range(&format!("{f}.bits_per_sample"), md.bits_per_sample, ranges::BITS_PER_SAMPLE)?;
    }
    let gain = |(lo, hi): (f64, f64)| (db_to_linear(lo), db_to_linear(hi));
    let loss = |f: &str, pl: &PathLoss| {
        check_range(&format!("{f}.beta_db (as a gain)"), pl.beta, gain(ranges::BETA_DB))?;
        check_range(&format!("{f}.alpha"), pl.alpha, ranges::ALPHA)
    };
    for (i, sn) in m.sensors.iter().enumerate() {
        let f = format!("sensors[{i}]");
        check_magnitude(&format!("{f}.position"), &[sn.position.x, sn.position.y], ranges::COORDINATE)?;
        if !power_in_range(sn.power_w) {
            let (lo, hi) = POWER_RANGE_W;
            return Err(invalid(format!("{f}.power_w"), format!("must be in [{lo:e}, {hi}] W, got {:e}", sn.power_w)));
        }
        if sn.model >= m.models.len() {
            return Err(invalid(
                format!("{f}.model"),
                format!("model index {} but {} models", sn.model, m.models.len()),
            ));
        }
        loss(&format!("{f}.loss"), &sn.default_loss)?;
        for (j, rg) in sn.regions.iter().enumerate() {
            loss(&format!("{f}.regions[{j}].loss"), &rg.loss)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mission read back from a trace is held to the same ranges (`trace replay`).
    #[test]
    fn missions_from_elsewhere_are_checked_alike() {
        let sc = crate::scenario::Scenario::load("factory").expect("factory");
        assert!(check_mission(&sc.mission).is_ok());
        let mut m = sc.mission.clone();
        m.models[1].b = 5e-324;
        assert!(matches!(check_mission(&m), Err(ScenarioError::Invalid { field, .. }) if field == "models[1].b"));
        let mut m = sc.mission.clone();
        m.sensors[0].model = 7;
        assert!(matches!(check_mission(&m), Err(ScenarioError::Invalid { field, .. }) if field == "sensors[0].model"));
        let mut m = sc.mission.clone();
        m.link.noise_w = 0.0;
        assert!(check_mission(&m).is_err());
        let mut m = sc.mission;
        m.weights.rate = f64::NAN;
        assert!(matches!(check_mission(&m), Err(ScenarioError::Invalid { field, .. }) if field == "weights.rate"));
    }
}
