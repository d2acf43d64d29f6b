//! Control requests: validated, applied to the mission between solves, answered with what was
//! applied or why it was refused. (`SetSensor` moves a sensor but keeps its regions: a moved
//! sensor's shadows must be re-derived by the operator, e.g. with `cldnav regions`.)

use cldnav_schema::{ControlKind, ControlRequest, SchemeCode, MAX_WAYPOINTS};

use super::wire;
use crate::model::channel::{power_in_range, POWER_RANGE_W};
use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::planner::limits::LimitError;
use crate::planner::mission::Mission;
use crate::planner::settings::{Deadline, WeightError, Weights};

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
    /// A waypoint is NaN or infinite, or inside an obstacle (any waypoint: the reference
    /// is tracked through every one of them).
    #[error("waypoint {0} is not usable: {1}")]
    BadWaypoint(usize, &'static str),
    /// No such sensor.
    #[error("no sensor {0} (the mission has {1})")]
    NoSensor(u32, usize),
    /// A sensor's new position is not usable.
    #[error("sensor {0}: {1}")]
    BadSensor(u32, &'static str),
    /// A sensor's new power is outside [`POWER_RANGE_W`] (the one bound the scenario files
    /// are checked against too: a power of 5e-324 W made every program infeasible).
    #[error("sensor {0}: power must be a finite number in [{lo:e}, {hi} W], got {1:e}", lo = POWER_RANGE_W.0, hi = POWER_RANGE_W.1)]
    BadPower(u32, f64),
    /// A deadline that [`Deadline::validate`] refuses (0 us is the default, half of T0).
    #[error("{0}")]
    BadDeadline(LimitError),
}

/// The weights as `name=value` pairs, in [`Weights::NAMES`] order (the control response's
/// text; values printed exactly, so a client can parse them back).
fn describe(w: &Weights) -> String {
    let values = [w.tracking, w.heading, w.speed, w.smoothness, w.rate, w.learning, w.safety];
    let pairs: Vec<String> = Weights::NAMES.iter().zip(values).map(|(name, v)| format!("{name}={v}")).collect();
    pairs.join(" ")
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
            Ok(format!("weights set: {}", describe(&mission.weights)))
        }
        ControlKind::SetScheme => {
            let scheme = wire::scheme(SchemeCode::from_u8(r.scheme).ok_or(ControlRefusal::UnknownScheme(r.scheme))?);
            mission.scheme = scheme;
            Ok(format!("scheme set to {scheme}"))
        }
        ControlKind::SetReference => {
            let n = r.waypoint_count as usize;
            let waypoints = match r.waypoints.get(..n) {
                Some(w) if n > 0 => w,
                _ => return Err(ControlRefusal::WaypointCount(r.waypoint_count)),
            };
            let mut reference = vec![robot_position];
            for (i, w) in waypoints.iter().enumerate() {
                if cldnav_schema::validate::coordinates("waypoint", w).is_err() {
                    return Err(ControlRefusal::BadWaypoint(i, "not a finite number within 1e6 m"));
                }
                let point = Vec2::new(w[0], w[1]);
                if obstacles.iter().any(|o| o.contains(point)) {
                    let what = if i + 1 == n { "the goal is inside an obstacle" } else { "inside an obstacle" };
                    return Err(ControlRefusal::BadWaypoint(i, what));
                }
                reference.push(point);
            }
            let goal = reference.last().copied().unwrap_or(robot_position);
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
            if !power_in_range(r.sensor_power_w) {
                return Err(ControlRefusal::BadPower(r.sensor_index, r.sensor_power_w));
            }
            let position = Vec2::new(p[0], p[1]);
            if obstacles.iter().any(|o| o.contains(position)) {
                return Err(ControlRefusal::BadSensor(r.sensor_index, "position is inside an obstacle"));
            }
            sensor.position = position;
            sensor.power_w = r.sensor_power_w;
            Ok(format!("sensor {} moved to ({:.2}, {:.2}), power {} W", sensor.name, p[0], p[1], r.sensor_power_w))
        }
        ControlKind::SetDeadline => {
            let settings = &mut mission.settings;
            settings.set_deadline(Deadline::from_micros(r.deadline_us)).map_err(ControlRefusal::BadDeadline)?;
            Ok(format!("deadline set to {} ms", settings.deadline().as_secs_f64() * 1e3))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use cldnav_schema::ControlKind;

    fn request(kind: ControlKind) -> ControlRequest {
        let mut r = std::mem::MaybeUninit::<ControlRequest>::uninit();
        // SAFETY: placement_default initialises every field.
        let mut r = unsafe {
            <ControlRequest as iceoryx2::prelude::PlacementDefault>::placement_default(r.as_mut_ptr());
            r.assume_init()
        };
        r.kind = kind as u8;
        r
    }

    #[test]
    fn deadline_requests_set_the_deadline_or_name_the_bound() {
        let sc = factory();
        let mut mission = sc.mission.clone();
        let mut r = request(ControlKind::SetDeadline);
        r.deadline_us = 10_000;
        assert_eq!(apply(&r, &mut mission, Vec2::new(1.0, 5.0), &sc.obstacles).unwrap(), "deadline set to 10 ms");
        assert_eq!(mission.settings.deadline, Deadline::Millis(10.0));
        for us in [1, 99, 60_000_001, u32::MAX] {
            r.deadline_us = us;
            let refusal = apply(&r, &mut mission, Vec2::new(1.0, 5.0), &sc.obstacles).unwrap_err();
            assert!(refusal.to_string().contains("0.1 to 60000 ms"), "{refusal}");
            assert_eq!(mission.settings.deadline, Deadline::Millis(10.0), "nothing applied");
        }
        r.deadline_us = 0;
        assert_eq!(apply(&r, &mut mission, Vec2::new(1.0, 5.0), &sc.obstacles).unwrap(), "deadline set to 100 ms");
        assert_eq!(mission.settings.deadline, Deadline::HalfStep);
    }

    fn factory() -> Scenario {
        Scenario::load("factory").expect("the built-in scene")
    }

    #[test]
    fn a_sensor_power_outside_the_planners_range_is_refused() {
        let sc = factory();
        let mut mission = sc.mission.clone();
        let mut r = request(ControlKind::SetSensor);
        r.sensor_position = [7.0, 8.6];
        for power in [5e-324, 0.0, -1.0, 1e-7, 10.5, 1e300, f64::NAN, f64::INFINITY] {
            r.sensor_power_w = power;
            let refusal = apply(&r, &mut mission, Vec2::new(1.0, 5.0), &sc.obstacles).unwrap_err();
            assert!(matches!(refusal, ControlRefusal::BadPower(0, _)), "{power}: {refusal}");
            assert!(refusal.to_string().contains("power must be a finite number in [1e-6, 10 W]"), "{refusal}");
            assert_eq!(mission.sensors[0].power_w, sc.mission.sensors[0].power_w, "nothing applied");
        }
        for power in [POWER_RANGE_W.0, 0.02, POWER_RANGE_W.1] {
            r.sensor_power_w = power;
            assert!(apply(&r, &mut mission, Vec2::new(1.0, 5.0), &sc.obstacles).is_ok(), "{power} W");
            assert_eq!(mission.sensors[0].power_w, power);
        }
    }

    #[test]
    fn every_waypoint_inside_an_obstacle_is_refused_not_only_the_goal() {
        let sc = factory();
        let mut mission = sc.mission.clone();
        let mut r = request(ControlKind::SetReference);
        // The crate spans [3.4, 4.6] x [4.7, 5.7].
        r.waypoint_count = 3;
        r.waypoints[..3].copy_from_slice(&[[2.0, 2.0], [4.0, 5.2], [20.0, 5.0]]);
        let refusal = apply(&r, &mut mission, Vec2::new(1.0, 5.0), &sc.obstacles).unwrap_err();
        assert_eq!(refusal, ControlRefusal::BadWaypoint(1, "inside an obstacle"));
        assert_eq!(mission.reference, sc.mission.reference, "nothing applied");
        r.waypoints[..3].copy_from_slice(&[[2.0, 2.0], [3.0, 3.0], [4.0, 5.2]]);
        let refusal = apply(&r, &mut mission, Vec2::new(1.0, 5.0), &sc.obstacles).unwrap_err();
        assert_eq!(refusal, ControlRefusal::BadWaypoint(2, "the goal is inside an obstacle"));
        r.waypoints[..3].copy_from_slice(&[[2.0, 2.0], [3.0, 3.0], [20.0, 5.0]]);
        assert!(apply(&r, &mut mission, Vec2::new(1.0, 5.0), &sc.obstacles).is_ok());
        assert_eq!(mission.reference.len(), 4);
        for count in [0, MAX_WAYPOINTS as u32 + 1, u32::MAX] {
            r.waypoint_count = count;
            let refusal = apply(&r, &mut mission, Vec2::new(1.0, 5.0), &sc.obstacles).unwrap_err();
            assert_eq!(refusal, ControlRefusal::WaypointCount(count));
        }
    }

    #[test]
    fn accepted_weights_are_echoed_as_name_value_pairs() {
        let sc = factory();
        let mut mission = sc.mission.clone();
        let mut r = request(ControlKind::SetWeights);
        r.weights = cldnav_schema::WeightsWire {
            tracking: 5.0,
            heading: 0.05,
            speed: 1.0,
            smoothness: 0.1,
            rate: 0.0,
            learning: 0.25,
            safety: 1.0,
        };
        let message = apply(&r, &mut mission, Vec2::new(1.0, 5.0), &sc.obstacles).unwrap();
        assert_eq!(
            message,
            "weights set: tracking=5 heading=0.05 speed=1 smoothness=0.1 rate=0 learning=0.25 safety=1"
        );
        assert!(!message.contains("Weights {"), "no Rust Debug text");
    }
}
