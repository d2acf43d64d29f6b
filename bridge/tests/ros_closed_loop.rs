//! The bridge against a real ROS 2 implementation: an rclpy robot simulator (Fast DDS from the
//! ROS 2 Kilted wheels) publishes odometry and a laser scan ray-cast from the true world, movers
//! included, sends its goal on `/goal_pose`, integrates the unicycle exactly from `/cmd_vel`, and
//! must reach the goal with no contact; the bridge talks to a real daemon over iceoryx2. Every
//! process runs inside a network namespace of the test's own.

mod common;

use std::path::Path;

use cldnav::scenario::Scenario;
use cldnav::sim::world::World;
use serde_json::{json, Value};

/// Seconds the simulator may take before it gives up (the runs take about 30 s).
const TIMEOUT_S: f64 = 90.0;
/// Seconds between two rows of a mover's table.
const TABLE_DT: f64 = 0.05;

fn vertices(p: &cldnav::model::geometry::ConvexPolygon2) -> Value {
    json!(p.vertices().iter().map(|v| [v.x, v.y]).collect::<Vec<_>>())
}

/// The simulator's world and the bridge's map for `scenario`.
fn world(scenario: &Scenario) -> (Value, Value) {
    let w = World::new(scenario);
    let still: Vec<Value> = scenario
        .obstacles
        .iter()
        .zip(&scenario.movers)
        .filter(|(_, m)| m.is_none())
        .map(|(o, _)| vertices(o))
        .collect();
    let rows = (TIMEOUT_S / TABLE_DT) as usize + 1;
    let movers: Vec<Value> = (0..scenario.obstacles.len())
        .filter(|&i| scenario.movers[i].is_some())
        .map(|i| {
            let table: Vec<Value> =
                (0..rows).filter_map(|k| w.obstacle_at(i, k as f64 * TABLE_DT)).map(|p| vertices(&p)).collect();
            json!({ "polygons": table })
        })
        .collect();
    let m = &scenario.mission;
    let goal = m.goal();
    let world = json!({
        "frame_id": "map", "base_frame": "base_link", "laser_frame": "base_scan",
        "table_dt": TABLE_DT,
        "static": still,
        "movers": movers,
        "start": scenario.start,
        "goal": [goal.x, goal.y, 0.0],
        "goal_tolerance_m": m.goal_tolerance,
        "footprint": vertices(&m.robot.footprint),
        "lidar": { "beams": 720, "range_max": 30.0, "range_sigma": 0.01, "rate_hz": 10.0 },
        "odom_rate_hz": 50.0,
        "timeout_s": TIMEOUT_S,
        "cmd_timeout_s": 0.5,
    });
    (world, json!({ "frame_id": "map", "polygons": still }))
}

fn closed_loop(name: &str) -> Value {
    let scenario = Scenario::load(name).expect("built-in scenario");
    let python = common::ros_python();
    let dir = common::profile_dir().join(format!("ros-closed-loop-{name}"));
    std::fs::create_dir_all(&dir).expect("output dir");
    let (world, map) = world(&scenario);
    let (world_path, map_path, result_path) = (dir.join("world.json"), dir.join("map.json"), dir.join("result.json"));
    std::fs::write(&world_path, world.to_string()).expect("world written");
    std::fs::write(&map_path, map.to_string()).expect("map written");
    let _ = std::fs::remove_file(&result_path);
    let prefix = format!("cldnav-bridge-test-{}-{name}", std::process::id());
    let status = common::in_netns(&common::ros_dir().join("closed_loop.sh"))
        .arg(common::cldnav_bin())
        .arg(common::bridge_bin())
        .arg(&python)
        .args([name, &prefix])
        .args([&world_path, &map_path, &result_path, &dir])
        .status()
        .expect("the closed loop runs");
    let logs = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap_or_default();
    let tail =
        |s: String| s.lines().rev().take(30).collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join("\n");
    let result: Value =
        std::fs::read_to_string(&result_path).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or_else(|| {
            panic!("no result ({status}); robot:\n{}\nbridge:\n{}", tail(logs("robot.log")), tail(logs("bridge.log")))
        });
    assert!(
        status.success() && result["reached"] == true && result["contact"] == false,
        "{name}: {status}, {result}\nrobot:\n{}\nbridge:\n{}\ndaemon:\n{}",
        tail(logs("robot.log")),
        tail(logs("bridge.log")),
        tail(logs("daemon.log"))
    );
    result
}

fn assert_reached(name: &str) {
    let r = closed_loop(name);
    eprintln!(
        "{name}: goal in {} s, min clearance {} m, {} commands",
        r["time_s"], r["min_clearance_m"], r["cmd_count"]
    );
    assert!(Path::new(&common::bridge_bin()).exists());
}

#[test]
fn an_rclpy_robot_reaches_the_goal_on_factory_through_the_bridge() {
    assert_reached("factory");
}

#[test]
fn an_rclpy_robot_reaches_the_goal_on_factory_traffic_through_the_bridge() {
    assert_reached("factory-traffic");
}
