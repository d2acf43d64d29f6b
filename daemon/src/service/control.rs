//! Control requests: validated, applied to the mission between solves, answered with what was
//! applied or why it was refused. (`SetSensor` moves a sensor but keeps its regions: a moved
//! sensor's shadows must be re-derived by the operator, e.g. with `cldnav regions`.)

use cldnav_schema::{ControlKind, ControlRequest, SchemeCode, MAX_WAYPOINTS};

use super::wire;
use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::planner::mission::Mission;
use crate::planner::settings::WeightError;

/// Why a control request was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(crate) enum ControlRefusal {
    /// Unknown request kind byte.
    #[error("unknown request kind {0}")]
    UnknownKind(u8),
    /// Unknown scheme byte.
    #[error("unknown scheme {0} (0 pmm-commu, 1 obca, 2 rda, 3 rda-commu, 4 cld)")]
    UnknownScheme(u8),
    /// A weight is negative, NaN, infinite or above `settings::MAX_WEIGHT`.
    #[error(transparent)]
    BadWeight(WeightError),
    /// Too few or too many waypoints.
    #[error("a reference needs 1 to {MAX_WAYPOINTS} waypoints, got {0}")]
    WaypointCount(u32),
    /// A waypoint is NaN or infinite, or the goal is inside an obstacle.
    #[error("waypoint {0} is not usable: {1}")]
    BadWaypoint(usize, &'static str),
    /// No such sensor.
    #[error("no sensor {0} (the mission has {1})")]
    NoSensor(u32, usize),
    /// A sensor's new position or power is not usable.
    #[error("sensor {0}: {1}")]
    BadSensor(u32, &'static str),
}

/// Applies `r` to `mission` (the robot's current position starts a new reference); returns a
/// description of what changed.
pub(crate) fn apply(
    r: &ControlRequest,
    mission: &mut Mission,
    robot_position: Vec2,
    obstacles: &[ConvexPolygon2],
) -> Result<String, ControlRefusal> {
    match ControlKind::from_u8(r.kind).ok_or(ControlRefusal::UnknownKind(r.kind))? {
        ControlKind::SetWeights => {
            let candidate = wire::weights(&r.weights);
            candidate.validate().map_err(ControlRefusal::BadWeight)?;
            mission.weights = candidate;
            Ok(format!("weights set to {:?}", mission.weights))
        }
        ControlKind::SetScheme => {
            let scheme = wire::scheme(SchemeCode::from_u8(r.scheme).ok_or(ControlRefusal::UnknownScheme(r.scheme))?);
            mission.scheme = scheme;
            Ok(format!("scheme set to {scheme}"))
        }
        ControlKind::SetReference => {
            let n = r.waypoint_count as usize;
            if n == 0 || n > MAX_WAYPOINTS {
                return Err(ControlRefusal::WaypointCount(r.waypoint_count));
            }
            let mut reference = vec![robot_position];
            for (i, w) in r.waypoints[..n].iter().enumerate() {
                if cldnav_schema::validate::coordinates("waypoint", w).is_err() {
                    return Err(ControlRefusal::BadWaypoint(i, "not a finite number within 1e6 m"));
                }
                reference.push(Vec2::new(w[0], w[1]));
            }
            let goal = *reference.last().expect("non-empty");
            if obstacles.iter().any(|o| o.contains(goal)) {
                return Err(ControlRefusal::BadWaypoint(n - 1, "the goal is inside an obstacle"));
            }
            mission.reference = reference;
            Ok(format!("reference set: {n} waypoints, goal ({:.2}, {:.2})", goal.x, goal.y))
        }
        ControlKind::SetSensor => {
            let i = r.sensor_index as usize;
            let count = mission.sensors.len();
            let sensor = mission.sensors.get_mut(i).ok_or(ControlRefusal::NoSensor(r.sensor_index, count))?;
            let p = r.sensor_position;
            if cldnav_schema::validate::coordinates("sensor", &p).is_err() {
                return Err(ControlRefusal::BadSensor(r.sensor_index, "position is not a finite number within 1e6 m"));
            }
            if !r.sensor_power_w.is_finite() || r.sensor_power_w <= 0.0 {
                return Err(ControlRefusal::BadSensor(r.sensor_index, "power must be a positive finite number"));
            }
            let position = Vec2::new(p[0], p[1]);
            if obstacles.iter().any(|o| o.contains(position)) {
                return Err(ControlRefusal::BadSensor(r.sensor_index, "position is inside an obstacle"));
            }
            sensor.position = position;
            sensor.power_w = r.sensor_power_w;
            Ok(format!("sensor {} moved to ({:.2}, {:.2}), power {} W", sensor.name, p[0], p[1], r.sensor_power_w))
        }
    }
}
