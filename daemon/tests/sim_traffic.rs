//! The simulator in a world that moves: a collision that happens only between two steps ends the
//! run and is reported with its obstacle and time; the summary's clearance and waiting fields;
//! `--no-prediction` hands the planner no motions while the world still moves.

use cldnav::scenario::{Scenario, BUILT_IN};
use cldnav::sim::closed_loop::{run, EndReason, RunLimits};
use cldnav::sim::summary::RunSummary;

/// The factory with `extra` (TOML of more `[[obstacles]]`) before its models.
fn factory_with(extra: &str) -> Scenario {
    let (_, text) = BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("built in");
    let cut = text.find("[[models]]").expect("models");
    Scenario::from_toml(&format!("{}{extra}\n{}", &text[..cut], &text[cut..])).expect("valid scenario")
}

/// A bar crossing the robot's start at 12 m/s during the first step: 0.9 m clear at both poses
/// of that step, through the robot half way. The run must end by a collision with the mover at
/// about 0.1 s, though every pose of the run is clear.
#[test]
fn a_collision_only_between_the_steps_ends_the_run() {
    let sc = factory_with(
        "[[obstacles]]\nname = \"bar\"\nvertices = [[0.5, 3.7], [2.0, 3.7], [2.0, 3.9], [0.5, 3.9]]\n\
         [obstacles.motion]\ntwist = { vy = 12.0 }\n",
    );
    let r = run(&sc, &RunLimits::default(), |_, _, _| {});
    assert_eq!(r.end, EndReason::Collision);
    assert_eq!(r.steps.len(), 1, "the first step");
    let s = RunSummary::of(&sc, sc.mission.scheme, &r);
    assert!(s.min_clearance_m > 0.5, "every pose is clear: {}", s.min_clearance_m);
    assert_eq!(s.collisions, 1);
    assert_eq!(s.collision_events.len(), 1);
    let e = &s.collision_events[0];
    assert_eq!((e.obstacle.as_str(), e.moving), ("bar", true));
    assert!(e.time_s > 0.05 && e.time_s < 0.15 && e.distance_m < 0.0, "{e:?}");
    assert!(s.min_clearance_moving_m < 0.0 && s.min_clearance_static_m > 0.5);
    assert_eq!(s.closest_mover.as_ref().map(|c| c.obstacle.as_str()), Some("bar"));
}

/// A slow mover that never comes near: the run reaches the goal; the clearances to static and
/// moving obstacles are reported apart, and the static one is at most the clearance at the
/// poses (it includes the poses and what lies between them).
#[test]
fn static_and_moving_clearances_are_reported_apart() {
    let sc = factory_with(
        "[[obstacles]]\nname = \"far\"\nvertices = [[2.8, 9.0], [3.2, 9.0], [3.2, 9.4], [2.8, 9.4]]\n\
         [obstacles.motion]\npath = [[8.0, 9.2]]\nspeed = 0.5\n",
    );
    let r = run(&sc, &RunLimits::default(), |_, _, _| {});
    let s = RunSummary::of(&sc, sc.mission.scheme, &r);
    assert!(s.reached_goal, "{:?}", s.end_reason);
    assert!(s.collision_events.is_empty() && s.collisions == 0);
    assert!(s.min_clearance_static_m <= s.min_clearance_m + 1e-12);
    assert!(s.min_clearance_static_m > 0.0 && s.min_clearance_static_m < 0.5, "{}", s.min_clearance_static_m);
    let far = s.closest_mover.as_ref().expect("a mover");
    assert_eq!(far.obstacle, "far");
    assert!(far.distance_m > 2.5, "the mover keeps to y > 9: {far:?}");
    assert_eq!(far.distance_m, s.min_clearance_moving_m);
}

/// `factory-traffic` is the factory's floor plus the forklift, the person and the cart.
#[test]
fn factory_traffic_is_the_factory_with_three_movers() {
    let traffic = Scenario::load("factory-traffic").expect("built in");
    let factory = Scenario::load("factory").expect("built in");
    assert_eq!(traffic.obstacles.len(), factory.obstacles.len() + 3);
    for (a, b) in traffic.obstacles.iter().zip(&factory.obstacles) {
        assert_eq!(a.vertices(), b.vertices());
    }
    let names: Vec<&str> = traffic.obstacle_names[8..].iter().map(String::as_str).collect();
    assert_eq!(names, ["forklift", "person", "cart"]);
    assert!(traffic.movers[..8].iter().all(Option::is_none) && traffic.movers[8..].iter().all(Option::is_some));
    assert!(factory.movers.iter().all(Option::is_none));
    let forklift = traffic.obstacles[8].vertices();
    let span = |k: usize| {
        forklift.iter().map(|v| v[k]).fold(f64::MIN, f64::max) - forklift.iter().map(|v| v[k]).fold(f64::MAX, f64::min)
    };
    assert_eq!((span(0), span(1)), (1.0, 2.0), "a 1 m x 2 m forklift");
}

/// A traced run of `factory-traffic` (at most the first 40 steps, to the forklift) with and without
/// prediction: the records hold the movers where the world had them at each step, the reported
/// motions only when the planner is told them, and the trace replays exactly either way.
#[test]
fn a_traffic_run_is_traced_with_its_movers_and_replays_exactly() {
    use cldnav::model::motion::motion_of;
    use cldnav::trace::{read, replay::replay, TraceWriter};
    let sc = Scenario::load("factory-traffic").expect("built in");
    let dir = std::env::temp_dir().join(format!("cldnav-sim-traffic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for prediction in [true, false] {
        let path = dir.join(format!("run-{prediction}.mcap"));
        let writer = TraceWriter::create(&path, 1 << 12).unwrap();
        let limits = RunLimits { max_steps: 40, prediction, ..RunLimits::default() };
        let r = cldnav::sim::closed_loop::run_traced(&sc, &limits, Some(&writer), |_, _, _| {});
        writer.finish().unwrap();
        let trace = read(&path).unwrap();
        assert_eq!(trace.solves.len(), r.steps.len());
        let world_forklift = |t: f64| {
            let m = sc.movers[8].as_ref().unwrap();
            m.shape_at(&sc.obstacles[8], t).centroid()
        };
        for rec in &trace.solves {
            let t = rec.state.unwrap().time_s;
            assert!((rec.obstacles[8].centroid() - world_forklift(t)).norm() < 1e-12, "the forklift at {t} s");
            if prediction {
                assert_eq!(rec.motions.len(), 11, "a motion per obstacle");
                let forklift = motion_of(&rec.motions, 8);
                let moving = t > 2.7 + 1e-9 && t < 2.7 + 7.6 / 1.2;
                assert_eq!(forklift.moves(), moving, "at {t} s");
                assert_eq!(motion_of(&rec.motions, 9).growth, 0.3, "the person's growth");
            } else {
                assert!(rec.motions.is_empty(), "--no-prediction tells the planner nothing");
            }
        }
        let first = &trace.solves[0].obstacles[8];
        let last = &trace.solves[trace.solves.len() - 1].obstacles[8];
        assert!((last.centroid() - first.centroid()).norm() > 1.0, "the forklift moved");
        let report = replay(&trace, |_| {});
        assert_eq!(report.replayed, trace.solves.len());
        assert!(report.max_abs_diff <= 1e-9, "replay differs by {}", report.max_abs_diff);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
