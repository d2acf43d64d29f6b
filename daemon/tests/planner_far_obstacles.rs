//! Cheap filters before expensive ones (issue 23, finding 5): a scene of 100,000 obstacles
//! beyond reach took 90 s and 512 MB for one replan (a quadratic search for repeats, and every
//! obstacle predicted along the horizon). Far obstacles are now passed by their bounding circles.

use std::time::Instant;

use cldnav::model::geometry::{ConvexPolygon2, Vec2};
use cldnav::planner::{Planner, Snapshot, WarmStart};
use cldnav::scenario::Scenario;

/// `n` 1 m squares on a grid 2 km away from the factory.
fn far_squares(n: usize) -> Vec<ConvexPolygon2> {
    (0..n)
        .map(|i| {
            let (x, y) = (2000.0 + 2.0 * (i % 400) as f64, 2000.0 + 2.0 * (i / 400) as f64);
            let v = [[x, y], [x + 1.0, y], [x + 1.0, y + 1.0], [x, y + 1.0]].map(|p| Vec2::new(p[0], p[1]));
            ConvexPolygon2::new(&v).expect("a square")
        })
        .collect()
}

#[test]
fn a_hundred_thousand_far_obstacles_change_no_plan_and_cost_one_pass() {
    let mut sc = Scenario::load("factory").expect("built in");
    // The plans are compared, not the machine's speed: no wall-clock deadline cuts MM short.
    sc.mission.settings.deadline = cldnav::Deadline::Off;
    let ledger = sc.mission.empty_ledger();
    let plan = |obstacles: &[ConvexPolygon2]| {
        let snap = Snapshot::new(sc.start_state(), obstacles, &sc.mission, &ledger);
        let started = Instant::now();
        let out = Planner::new().plan(&snap, &mut WarmStart::default());
        (out, started.elapsed())
    };
    let (near, near_time) = plan(&sc.obstacles);
    let mut crowded = sc.obstacles.clone();
    crowded.extend(far_squares(100_000));
    let (far, far_time) = plan(&crowded);
    println!("replan: {near_time:?} on the factory, {far_time:?} with 100,000 far obstacles added");
    assert_eq!(far.status, near.status);
    assert_eq!(far.plan, near.plan, "the far obstacles change nothing, not even a clearance");
    assert_eq!(far.diagnostics.obstacles_in_reach, near.diagnostics.obstacles_in_reach);
    // A bound on the complexity, not a speed target: 90 s before, a few tens of ms of
    // arithmetic now (the near replan itself takes about as long).
    assert!(far_time.as_secs_f64() < 5.0 + 10.0 * near_time.as_secs_f64(), "{far_time:?} against {near_time:?}");
}

#[test]
fn a_scenario_lists_at_most_ten_thousand_obstacles() {
    let (_, text) = cldnav::scenario::BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("built in");
    let cut = text.find("[[models]]").expect("models section");
    let square = |i: usize| {
        let (x, y) = (2000.0 + 2.0 * (i % 200) as f64, 2000.0 + 2.0 * (i / 200) as f64);
        format!(
            "[[obstacles]]\nvertices = [[{x}, {y}], [{}, {y}], [{}, {}], [{x}, {}]]\n",
            x + 1.0,
            x + 1.0,
            y + 1.0,
            y + 1.0
        )
    };
    let with = |n: usize| {
        let extra: String = (0..n).map(square).collect();
        Scenario::from_toml(&format!("{}{extra}\n{}", &text[..cut], &text[cut..]))
    };
    let existing = Scenario::load("factory").expect("built in").obstacles.len();
    assert!(with(10_000 - existing).is_ok(), "10,000 in all are taken");
    match with(10_001 - existing) {
        Err(cldnav::scenario::ScenarioError::Invalid { field, message }) => {
            assert_eq!(field, "obstacles");
            assert!(message.contains("at most 10000"), "{message}");
        }
        other => panic!("10,001 must be refused with the field named: {:?}", other.map(|s| s.obstacles.len())),
    }
}
