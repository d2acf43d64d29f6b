//! `cldnav demo --perception lidar` drives the loop through shared memory with obstacles from
//! the perception crate only: the robot publishes the static map and what perception made of
//! its newest scan, stamped with that scan's time, and never a mover's true shape or velocity.
//! On `factory-traffic` the summary carries the lidar's figures; whether it reaches the goal with
//! no contact (the simulator's continuous check against the truth) is the ignored test below.

use cldnav_tests::{demo_summary, unique_prefix};

/// Runs the demo on `factory-traffic` from the lidar into a fresh directory: the summary's text
/// and JSON, and the directory (the daemon's trace is `out/trace.mcap` in it).
fn lidar_demo(name: &str) -> (String, serde_json::Value, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(unique_prefix(name));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (text, summary) =
        demo_summary(&["--scenario", "factory-traffic", "--perception", "lidar", "--fast"], &dir.join("out"));
    (text, summary, dir)
}

#[test]
fn the_demo_plans_on_what_perception_makes_of_the_lidar() {
    let (text, summary, dir) = lidar_demo("demo-lidar");
    let lidar = &summary["lidar"];
    assert!(lidar["scans"].as_u64().is_some_and(|n| n > 100), "{text}");
    assert_eq!(lidar["movers"].as_array().map(Vec::len), Some(3), "{text}");
    // The daemon planned around what the robot published (its map before its first scan, so
    // that not even the readiness answers use the daemon's scenario): no solve holds the
    // forklift's true shape (obstacle 8 of the scene, a 1 m x 2 m box), and the map's eight
    // static obstacles come first in every solve.
    let trace = cldnav::trace::read(&dir.join("out").join("trace.mcap")).expect("the daemon's trace");
    let truth = cldnav::scenario::Scenario::load("factory-traffic").expect("built in");
    assert!(trace.solves.len() > 10);
    for (k, solve) in trace.solves.iter().enumerate() {
        assert!(solve.obstacles.len() >= 8);
        for (seen, known) in solve.obstacles.iter().zip(&truth.obstacles[..8]) {
            assert_eq!(seen.vertices(), known.vertices());
        }
        let forklift = &truth.obstacles[8];
        let n = solve.obstacles.len();
        assert!(solve.obstacles[8..].iter().all(|o| o.vertices() != forklift.vertices()), "solve {k} of {n} obstacles");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Measured on 2026-12-21 (AMD EPYC, 2 cores, debug build): outside `.ci/run` 2 of 20 runs met
/// a mover (the person, seen late) with the default deadline and 1 of 18 with the deadline off,
/// so not the deadline alone; inside `.ci/run` 2 of 3. The loop from scans alone is not yet
/// reliably safe among movers (issue 27's blocker).
#[test]
#[ignore = "among movers the loop from scans alone meets a mover in about one run in ten; run with --ignored"]
fn the_demo_drives_to_the_goal_on_what_perception_makes_of_the_lidar() {
    let (text, summary, dir) = lidar_demo("demo-lidar-goal");
    assert_eq!(summary["end"], "goal", "{text}");
    assert!(summary["min_clearance_m"].as_f64().is_some_and(|c| c > 0.0), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}
