//! `[obstacles.motion]`: a mover's script, delay, growth and velocity noise, each field in its
//! range ([`limits`]) with the field named.

use super::file::MotionSpec;
use super::mover::{Mover, PathMode, Script};
use super::{invalid, ScenarioError};
use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::planner::limits::{self, check_magnitude, check_range};

/// The mover of obstacle `field` (`obstacles[i].motion`) whose time-0 shape is `shape`.
pub(super) fn mover(field: &str, spec: &MotionSpec, shape: &ConvexPolygon2) -> Result<Mover, ScenarioError> {
    let script = match (&spec.twist, &spec.path) {
        (Some(_), Some(_)) => return Err(invalid(field, "gives both `twist` and `path`: choose one")),
        (None, None) => return Err(invalid(field, "gives neither `twist` nor `path`")),
        (Some(t), None) => {
            for (name, given) in [("speed", spec.speed.is_some()), ("mode", spec.mode.is_some())] {
                if given {
                    return Err(invalid(format!("{field}.{name}"), "applies to a `path`, not to a `twist`"));
                }
            }
            let f = format!("{field}.twist");
            check_magnitude(&format!("{f}.vx"), &[t.vx], limits::MOVER_SPEED.1)?;
            check_magnitude(&format!("{f}.vy"), &[t.vy], limits::MOVER_SPEED.1)?;
            let velocity = Vec2::new(t.vx, t.vy);
            if velocity.norm() > limits::MOVER_SPEED.1 {
                return Err(invalid(
                    f,
                    format!("speed {:e} m/s exceeds {:e} m/s", velocity.norm(), limits::MOVER_SPEED.1),
                ));
            }
            check_magnitude(&format!("{f}.yaw_rate"), &[t.yaw_rate], limits::MOVER_YAW_RATE)?;
            Script::Twist { velocity, yaw_rate: t.yaw_rate }
        }
        (None, Some(points)) => path(field, spec, points, shape)?,
    };
    check_range(&format!("{field}.start_delay_s"), spec.start_delay_s, limits::MOVER_START_DELAY_S)?;
    check_range(&format!("{field}.growth"), spec.growth, limits::MOVER_GROWTH)?;
    check_range(&format!("{field}.velocity_noise"), spec.velocity_noise, limits::MOVER_VELOCITY_NOISE)?;
    Ok(Mover { script, start_delay_s: spec.start_delay_s, growth: spec.growth, velocity_noise: spec.velocity_noise })
}

/// A path script: the shape's vertex centroid, then the waypoints, at `speed`, per `mode`.
fn path(field: &str, spec: &MotionSpec, points: &[[f64; 2]], shape: &ConvexPolygon2) -> Result<Script, ScenarioError> {
    let speed = spec.speed.ok_or_else(|| invalid(format!("{field}.speed"), "required with a `path`"))?;
    check_range(&format!("{field}.speed"), speed, limits::MOVER_SPEED)?;
    let mode = match spec.mode.as_deref() {
        None | Some("back_and_forth") => PathMode::BackAndForth,
        Some("loop") => PathMode::Loop,
        Some("once") => PathMode::Once,
        Some(other) => {
            return Err(invalid(
                format!("{field}.mode"),
                format!("must be \"back_and_forth\", \"loop\" or \"once\", got \"{other}\""),
            ))
        }
    };
    if points.is_empty() {
        return Err(invalid(format!("{field}.path"), "needs at least one waypoint"));
    }
    let mut waypoints = vec![shape.centroid()];
    for (i, p) in points.iter().enumerate() {
        let f = format!("{field}.path[{i}]");
        check_magnitude(&f, p, limits::COORDINATE)?;
        let p = Vec2::new(p[0], p[1]);
        if waypoints.last().is_some_and(|q| (p - q).norm() < limits::MOVER_LEG_M) {
            return Err(invalid(f, "same as the waypoint before it (the first waypoint follows the vertex centroid)"));
        }
        waypoints.push(p);
    }
    Ok(Script::Path { waypoints, speed, mode })
}

#[cfg(test)]
mod tests {
    use crate::scenario::mover::{PathMode, Script};
    use crate::scenario::{Scenario, ScenarioError, BUILT_IN};

    /// The factory with one more obstacle, a 0.4 m box at (3, 8), moving per `motion` (TOML
    /// lines of `[obstacles.motion]`).
    fn with_mover(motion: &str) -> Result<Scenario, ScenarioError> {
        let (_, text) = BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("built in");
        let cut = text.find("[[models]]").expect("models section");
        let mover = format!(
            "[[obstacles]]\nname = \"mover\"\nvertices = [[2.8, 7.8], [3.2, 7.8], [3.2, 8.2], [2.8, 8.2]]\n\
             [obstacles.motion]\n{motion}\n\n"
        );
        Scenario::from_toml(&format!("{}{mover}{}", &text[..cut], &text[cut..]))
    }

    /// The field and message of the refusal of `motion`.
    fn refused(motion: &str) -> (String, String) {
        match with_mover(motion) {
            Err(ScenarioError::Invalid { field, message }) => (field, message),
            other => panic!("{motion}: must be refused with a field, got {other:?}"),
        }
    }

    const F: &str = "obstacles[8].motion";

    #[test]
    fn a_valid_twist_and_a_valid_path() {
        let sc = with_mover("twist = { vx = 0.5, yaw_rate = -0.2 }\nstart_delay_s = 1.5\ngrowth = 0.1").unwrap();
        let m = sc.movers[8].as_ref().expect("a mover");
        assert_eq!(m.script, Script::Twist { velocity: crate::model::geometry::Vec2::new(0.5, 0.0), yaw_rate: -0.2 });
        assert_eq!((m.start_delay_s, m.growth, m.velocity_noise), (1.5, 0.1, 0.0));
        assert!(sc.movers[..8].iter().all(Option::is_none), "the factory's own obstacles stand still");
        let sc =
            with_mover("path = [[6.0, 8.0], [6.0, 9.0]]\nspeed = 1.0\nmode = \"loop\"\nvelocity_noise = 0.2").unwrap();
        match &sc.movers[8].as_ref().expect("a mover").script {
            Script::Path { waypoints, speed, mode } => {
                assert_eq!(waypoints.len(), 3, "the centroid, then the two waypoints");
                assert!((waypoints[0] - crate::model::geometry::Vec2::new(3.0, 8.0)).norm() < 1e-12);
                assert_eq!((*speed, *mode), (1.0, PathMode::Loop));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn every_twist_field_is_checked_by_name() {
        for (motion, field) in [
            ("twist = { vx = nan }", "twist.vx"),
            ("twist = { vx = 31.0 }", "twist.vx"),
            ("twist = { vy = -inf }", "twist.vy"),
            ("twist = { vy = -30.5 }", "twist.vy"),
            ("twist = { vx = 25.0, vy = 25.0 }", "twist"),
            ("twist = { yaw_rate = 10.5 }", "twist.yaw_rate"),
            ("twist = { yaw_rate = nan }", "twist.yaw_rate"),
            ("twist = { vx = 1.0 }\nspeed = 1.0", "speed"),
            ("twist = { vx = 1.0 }\nmode = \"loop\"", "mode"),
        ] {
            assert_eq!(refused(motion).0, format!("{F}.{field}"), "{motion}");
        }
        assert!(refused("twist = { vx = 25.0, vy = 25.0 }").1.contains("speed"));
    }

    #[test]
    fn every_path_field_is_checked_by_name() {
        for (motion, field) in [
            ("path = [[6.0, 8.0]]", ".speed"),
            ("path = [[6.0, 8.0]]\nspeed = 0.0", ".speed"),
            ("path = [[6.0, 8.0]]\nspeed = 31.0", ".speed"),
            ("path = [[6.0, 8.0]]\nspeed = 1.0\nmode = \"pingpong\"", ".mode"),
            ("path = []\nspeed = 1.0", ".path"),
            ("path = [[6.0, nan]]\nspeed = 1.0", ".path[0]"),
            ("path = [[6.0, 8.0], [6.0, 2e6]]\nspeed = 1.0", ".path[1]"),
            ("path = [[3.0, 8.0]]\nspeed = 1.0", ".path[0]"),
            ("path = [[6.0, 8.0], [6.0, 8.0]]\nspeed = 1.0", ".path[1]"),
        ] {
            assert_eq!(refused(motion).0, format!("{F}{field}"), "{motion}");
        }
        assert!(refused("path = [[6.0, 8.0]]\nspeed = 1.0\nmode = \"pingpong\"").1.contains("pingpong"));
    }

    #[test]
    fn delay_growth_and_noise_are_checked_by_name() {
        for (extra, field) in [
            ("start_delay_s = -1.0", "start_delay_s"),
            ("start_delay_s = inf", "start_delay_s"),
            ("growth = -0.1", "growth"),
            ("growth = 10.5", "growth"),
            ("velocity_noise = -0.1", "velocity_noise"),
            ("velocity_noise = 6.0", "velocity_noise"),
        ] {
            assert_eq!(refused(&format!("twist = {{ vx = 1.0 }}\n{extra}")).0, format!("{F}.{field}"), "{extra}");
        }
        assert_eq!(refused("growth = 0.1").0, F, "neither twist nor path");
        assert_eq!(refused("twist = { vx = 1.0 }\npath = [[6.0, 8.0]]\nspeed = 1.0").0, F, "both");
        assert!(matches!(with_mover("twist = { vz = 1.0 }"), Err(ScenarioError::Parse(m)) if m.contains("vz")));
        assert!(matches!(with_mover("twist = { vx = 1.0 }\nacceleration = 1.0"), Err(ScenarioError::Parse(_))));
    }

    /// A mover standing over a floor sensor at time 0 is allowed (it would pass over it later
    /// anyway); a static obstacle there is refused as before.
    #[test]
    fn a_mover_may_start_over_a_sensor_a_static_obstacle_may_not() {
        let (_, text) = BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("built in");
        let cut = text.find("[[models]]").expect("models section");
        // Sensor s1 stands at (7.0, 8.6).
        let over = |motion: &str| {
            let o = format!(
                "[[obstacles]]\nname = \"cart\"\nvertices = [[6.8, 8.4], [7.2, 8.4], [7.2, 8.8], [6.8, 8.8]]\n{motion}\n"
            );
            Scenario::from_toml(&format!("{}{o}{}", &text[..cut], &text[cut..]))
        };
        let sc = over("[obstacles.motion]\ntwist = { vx = 0.5 }\n").expect("a mover over a sensor is allowed");
        assert!(sc.movers[8].is_some());
        match over("") {
            Err(ScenarioError::Invalid { field, message }) => {
                assert_eq!(field, "sensors[0].position");
                assert!(message.contains("cart"), "{message}");
            }
            other => panic!("a static obstacle over a sensor must be refused: {:?}", other.map(|_| ())),
        }
    }

    #[test]
    fn a_mover_may_not_start_on_the_robot() {
        let (_, text) = BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("built in");
        let cut = text.find("[[models]]").expect("models section");
        let on_robot =
            "[[obstacles]]\nname = \"crossing\"\nvertices = [[0.9, 4.9], [1.1, 4.9], [1.1, 5.1], [0.9, 5.1]]\n\
                        [obstacles.motion]\ntwist = { vy = 1.0 }\n\n";
        match Scenario::from_toml(&format!("{}{on_robot}{}", &text[..cut], &text[cut..])) {
            Err(ScenarioError::Invalid { field, message }) => {
                assert_eq!(field, "mission.start");
                assert!(message.contains("crossing"), "{message}");
            }
            other => panic!("must be refused: {other:?}"),
        }
    }
}
