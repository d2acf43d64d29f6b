//! `cldnav demo --scenario factory-traffic` drives the whole loop through shared memory with
//! the scene's movers: the robot publishes them every tick where they are, so the daemon's trace
//! holds them moving; the demo's summary reports the clearance to them (between the poses too).

use cldnav_tests::{demo_summary, unique_prefix};

#[test]
fn the_demo_publishes_the_movers_every_tick() {
    let dir = std::env::temp_dir().join(unique_prefix("demo-traffic"));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let out = dir.join("out");
    let (text, summary) = demo_summary(&["--scenario", "factory-traffic", "--fast"], &out);
    assert!(summary["min_clearance_moving_m"].is_number(), "{text}");
    assert!(summary["steps"].as_u64().unwrap() > 10, "{text}");
    let trace = cldnav::trace::read(&out.join("trace.mcap")).expect("the daemon's trace");
    assert!(trace.solves.len() > 10);
    let forklift: Vec<f64> = trace.solves.iter().map(|r| r.obstacles[8].centroid().y).collect();
    let (first, last) = (forklift[0], forklift[forklift.len() - 1]);
    assert!((first - 1.2).abs() < 1e-9, "the forklift starts at y = 1.2: {first}");
    assert!(last > first + 1.0, "and has moved north by the last solve: {last}");
    let _ = std::fs::remove_dir_all(&dir);
}
