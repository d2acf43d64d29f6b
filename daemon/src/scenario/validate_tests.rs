//! Unit tests of `validate.rs`: each section refused at each end of its ranges, with the field named.

use super::*;
use crate::scenario::BUILT_IN;

fn factory() -> ScenarioFile {
    let (_, text) = BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("built in");
    ScenarioFile::parse(text).expect("factory parses")
}

/// Validates `file` and returns the field of the error, with its message.
fn refused(file: &ScenarioFile) -> (String, String) {
    match file.validate() {
        Ok(_) => panic!("must be refused"),
        Err(ScenarioError::Invalid { field, message }) => (field, message),
        Err(e) => panic!("not a field error: {e}"),
    }
}

#[test]
fn the_built_in_scenes_are_valid() {
    for (name, text) in BUILT_IN {
        let sc = ScenarioFile::parse(text).and_then(|f| f.validate());
        assert!(sc.is_ok(), "{name}: {:?}", sc.err());
    }
}

#[test]
fn robot_section() {
    let mut f = factory();
    f.robot.kinematics = "tank".into();
    let (field, message) = refused(&f);
    assert_eq!(field, "robot.kinematics");
    assert!(message.contains("tank"), "{message}");
    let mut f = factory();
    f.robot.footprint = vec![[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]];
    assert_eq!(refused(&f).0, "robot.footprint");
    let mut f = factory();
    f.robot.nominal_speed = 2.0;
    assert_eq!(refused(&f).0, "robot.nominal_speed");
}

#[test]
fn planner_section() {
    let mut f = factory();
    f.planner.horizon = 0;
    assert_eq!(refused(&f).0, "planner.horizon");
    let mut f = factory();
    f.planner.d_max = 0.01;
    assert_eq!(refused(&f).0, "planner.d_max");
    let mut f = factory();
    f.planner.trust_heading_rad = f64::NAN;
    assert_eq!(refused(&f).0, "planner.trust_heading_rad");
    for bad in [0.0, -1.0, f64::NAN, 1e5, 0.1] {
        let mut f = factory();
        f.planner.stall_window_s = bad;
        let (field, message) = refused(&f);
        assert_eq!(field, "planner.stall_window_s", "{bad}: {message}");
    }
}

#[test]
fn weights_section() {
    let mut f = factory();
    f.weights.learning = -1.0;
    let (field, message) = refused(&f);
    assert_eq!(field, "weights.learning");
    assert!(message.contains("-1"), "{message}");
}

#[test]
fn mission_section() {
    let mut f = factory();
    f.mission.scheme = "fastest".into();
    assert_eq!(refused(&f).0, "mission.scheme");
    let mut f = factory();
    f.mission.goal = [f.mission.start[0], f.mission.start[1]];
    assert_eq!(refused(&f).0, "mission.goal");
    let mut f = factory();
    f.mission.waypoints = vec![[3.0, f64::INFINITY]];
    assert_eq!(refused(&f).0, "mission.waypoints[0]");
    let mut f = factory();
    f.mission.start = [4.0, 5.2, 0.0];
    let (field, message) = refused(&f);
    assert_eq!(field, "mission.start");
    assert!(message.contains("crate"), "{message}");
}

#[test]
fn channel_section() {
    let mut f = factory();
    f.channel.bandwidth_hz = 0.0;
    assert_eq!(refused(&f).0, "channel.bandwidth_hz");
}

#[test]
fn obstacles_section() {
    let mut f = factory();
    f.obstacles[2].vertices = vec![[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]];
    assert_eq!(refused(&f).0, "obstacles[2].vertices");
}

#[test]
fn lanes_section() {
    let lane = |path: Vec<[f64; 2]>| LaneSpec { name: String::new(), path };
    let mut f = factory();
    f.lanes = vec![lane(vec![[0.0, 5.0], [20.0, 5.0]]), lane(vec![[9.0, 1.0], [9.0, 9.0], [12.0, 9.0]])];
    let sc = f.validate().expect("two lanes");
    assert_eq!(sc.mission.lanes[1].name, "lane1");
    f.lanes[1] = lane(vec![[9.0, 1.0]]);
    assert_eq!(refused(&f).0, "lanes[1].path");
    f.lanes[1] = lane(vec![[9.0, 1.0], [9.0, 1.0], [9.0, 3.0]]);
    assert_eq!(refused(&f), ("lanes[1].path".into(), "two consecutive points are the same".into()));
    f.lanes[1] = lane(vec![[9.0, 1.0], [9.0, f64::NAN]]);
    assert_eq!(refused(&f).0, "lanes[1].path[1]");
    f.lanes[1] = lane(vec![[9.0, 1.0], [9.0, 1e12]]);
    assert_eq!(refused(&f).0, "lanes[1].path[1]");
}

#[test]
fn models_section() {
    let mut f = factory();
    f.models[1].name = f.models[0].name.clone();
    let (field, message) = refused(&f);
    assert_eq!(field, "models[1].name");
    assert!(message.contains("duplicate"), "{message}");
    let mut f = factory();
    f.models[0].b = 0.0;
    assert_eq!(refused(&f).0, "models[0].b");
}

#[test]
fn sensors_section() {
    let mut f = factory();
    f.sensors[0].model = "gpt".into();
    assert_eq!(refused(&f).0, "sensors[0].model");
    let mut f = factory();
    f.sensors[1].loss.alpha = 11.0;
    assert_eq!(refused(&f).0, "sensors[1].loss.alpha");
    let mut f = factory();
    f.sensors[0].position = [4.0, 5.2];
    assert_eq!(refused(&f).0, "sensors[0].position");
}

#[test]
fn regions_of_a_sensor() {
    let mut f = factory();
    f.sensors[1].regions[0].vertices.truncate(2);
    let (field, message) = refused(&f);
    assert_eq!(field, "sensors[1].regions[0].vertices");
    assert!(message.contains("3 vertices"), "{message}");
}

#[test]
fn truth_section() {
    let mut f = factory();
    f.truth.sensors.push(super::super::file::TruthSensorSpec { name: "s7".into(), loss: None, regions: None });
    let (field, message) = refused(&f);
    assert_eq!(field, "truth.sensors[0].name");
    assert!(message.contains("s7"), "{message}");
}

/// Finding 3 (issue 13): `b = 5e-324` passed "positive" and panicked in the program builder
/// (the power cone's exponent `1 / (1 + b)` rounds to 1). Every number the planner uses has a
/// range it can take; each end is refused with the field named.
#[test]
fn models_within_what_the_solver_takes() {
    for (set, field) in [
        (&(|m: &mut ModelSpec| m.b = 5e-324) as &dyn Fn(&mut ModelSpec), "models[0].b"),
        (&|m: &mut ModelSpec| m.b = 1e-17, "models[0].b"),
        (&|m: &mut ModelSpec| m.b = 1e300, "models[0].b"),
        (&|m: &mut ModelSpec| m.a = 5e-324, "models[0].a"),
        (&|m: &mut ModelSpec| m.a = 1e300, "models[0].a"),
        (&|m: &mut ModelSpec| m.historical_samples = 1e-300, "models[0].historical_samples"),
        (&|m: &mut ModelSpec| m.historical_samples = 1e300, "models[0].historical_samples"),
        (&|m: &mut ModelSpec| m.bits_per_sample = 5e-324, "models[0].bits_per_sample"),
        (&|m: &mut ModelSpec| m.bits_per_sample = 1e300, "models[0].bits_per_sample"),
    ] {
        let mut f = factory();
        set(&mut f.models[0]);
        let (got, message) = refused(&f);
        assert_eq!(got, field, "{message}");
        assert!(message.contains("must be in"), "{message}");
    }
}

#[test]
fn sensors_within_what_the_solver_takes() {
    let mut f = factory();
    f.sensors[0].power_w = 5e-324;
    let (field, message) = refused(&f);
    assert_eq!(field, "sensors[0].power_w");
    assert!(message.contains("1e-6"), "{message}");
    let mut f = factory();
    f.sensors[1].power_w = 1e3;
    assert_eq!(refused(&f).0, "sensors[1].power_w");
    let mut f = factory();
    f.sensors[0].loss.beta_db = 1e300;
    assert_eq!(refused(&f).0, "sensors[0].loss.beta_db");
    let mut f = factory();
    f.sensors[1].regions[0].loss.beta_db = -1e300;
    assert_eq!(refused(&f).0, "sensors[1].regions[0].loss.beta_db");
    let mut f = factory();
    f.sensors[0].position = [1e7, 0.0];
    assert_eq!(refused(&f).0, "sensors[0].position");
}

#[test]
fn channel_within_what_the_solver_takes() {
    for (set, field) in [
        (&(|c: &mut ChannelSpec| c.bandwidth_hz = 5e-324) as &dyn Fn(&mut ChannelSpec), "channel.bandwidth_hz"),
        (&|c: &mut ChannelSpec| c.bandwidth_hz = 1e300, "channel.bandwidth_hz"),
        (&|c: &mut ChannelSpec| c.antennas = 1e-300, "channel.antennas"),
        (&|c: &mut ChannelSpec| c.antennas = 1e300, "channel.antennas"),
        (&|c: &mut ChannelSpec| c.noise_dbm = -1e300, "channel.noise_dbm"),
        (&|c: &mut ChannelSpec| c.noise_dbm = 1e300, "channel.noise_dbm"),
    ] {
        let mut f = factory();
        set(&mut f.channel);
        assert_eq!(refused(&f).0, field);
    }
}

#[test]
fn robot_and_planner_within_what_the_solver_takes() {
    let mut f = factory();
    f.robot.acceleration = 5e-324;
    assert_eq!(refused(&f).0, "robot.acceleration");
    let mut f = factory();
    f.robot.turn_rate = 1e300;
    assert_eq!(refused(&f).0, "robot.turn_rate");
    let mut f = factory();
    f.robot.speed = [-1e300, 1.0];
    assert_eq!(refused(&f).0, "robot.speed");
    let mut f = factory();
    f.robot.turn = [-1e300, 1e300];
    assert_eq!(refused(&f).0, "robot.turn");
    let mut f = factory();
    f.robot.nominal_speed = 5e-324;
    assert_eq!(refused(&f).0, "robot.nominal_speed");
    let mut f = factory();
    f.robot.footprint = vec![[-1e300, -1.0], [1e300, -1.0], [1e300, 1.0], [-1e300, 1.0]];
    assert_eq!(refused(&f).0, "robot.footprint[0]");
    let mut f = factory();
    f.planner.step_s = 5e-324;
    assert_eq!(refused(&f).0, "planner.step_s");
    let mut f = factory();
    f.planner.step_s = 1e300;
    assert_eq!(refused(&f).0, "planner.step_s");
    let mut f = factory();
    f.planner.max_mm_iterations = usize::MAX;
    assert_eq!(refused(&f).0, "planner.max_mm_iterations");
    let mut f = factory();
    f.planner.slack_penalty = 1e300;
    assert_eq!(refused(&f).0, "planner.slack_penalty");
    for ms in [0.0, -1.0, f64::NAN, 1e9] {
        let mut g = factory();
        g.planner.deadline = crate::planner::settings::Deadline::Millis(ms);
        assert_eq!(refused(&g).0, "planner.deadline_ms", "{ms}");
    }
    let mut f = factory();
    f.planner.trust_position_m = 5e-324;
    assert_eq!(refused(&f).0, "planner.trust_position_m");
    let mut f = factory();
    f.planner.d_max = 1e300;
    assert_eq!(refused(&f).0, "planner.d_max");
    let mut f = factory();
    f.mission.goal_tolerance = 1e300;
    assert_eq!(refused(&f).0, "mission.goal_tolerance");
    let mut f = factory();
    f.mission.start = [1.0, 5.0, 1e300];
    assert_eq!(refused(&f).0, "mission.start");
    let mut f = factory();
    f.obstacles[0].vertices[0] = [-1e300, 4.7];
    assert_eq!(refused(&f).0, "obstacles[0].vertices[0]");
}

/// Finding 9 (issue 13): a waypoint inside an obstacle was accepted.
#[test]
fn a_waypoint_inside_an_obstacle_is_refused() {
    let mut f = factory();
    f.mission.waypoints = vec![[2.0, 5.0], [4.0, 5.2]];
    let (field, message) = refused(&f);
    assert_eq!(field, "mission.waypoints[1]");
    assert!(message.contains("crate"), "{message}");
}

/// `[robot.lidar]` (appended: a TOML table may stand anywhere): its keys over the defaults, an
/// unknown key refused by name, a value out of range refused with its field.
#[test]
fn lidar_table() {
    let (_, text) = BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("built in");
    let with = |table: &str| ScenarioFile::parse(&format!("{text}\n[robot.lidar]\n{table}\n"));
    let sc = with("beams = 360\nrate_hz = 15.0\nmounting = [0.2, 0.0, 0.0]").and_then(|f| f.validate()).expect("valid");
    let expected =
        super::super::lidar::LidarSpec { beams: 360, rate_hz: 15.0, mounting: [0.2, 0.0, 0.0], ..Default::default() };
    assert_eq!(sc.lidar, expected);
    assert_eq!(factory().validate().expect("valid").lidar, super::super::lidar::LidarSpec::default());
    match with("range = 3.0") {
        Err(ScenarioError::Parse(m)) => assert!(m.contains("range"), "{m}"),
        other => panic!("unknown key taken: {:?}", other.map(|_| ())),
    }
    assert_eq!(refused(&with("beams = 0").expect("parses")).0, "robot.lidar.beams");
    assert_eq!(refused(&with("rate_hz = 0.0").expect("parses")).0, "robot.lidar.rate_hz");
}
