//! The bridge against a real ROS 2 implementation: an rclpy robot simulator (Fast DDS from the
//! ROS 2 Kilted wheels) publishes odometry and a laser scan ray-cast from the true world, movers
//! included, sends its goal on `/goal_pose`, integrates the unicycle exactly from `/cmd_vel`, and
//! must reach the goal with no contact; the bridge talks to a real daemon over iceoryx2. Every
//! process runs inside a network namespace of the test's own.

mod common;

use cldnav::scenario::Scenario;
use serde_json::Value;

/// Seconds the simulator may take before it gives up (the runs take about 30 s).
const TIMEOUT_S: f64 = 90.0;

#[path = "common/world.rs"]
mod world_json;

fn closed_loop(name: &str) -> Value {
    let scenario = Scenario::load(name).expect("built-in scenario");
    let python = common::ros_python();
    let dir = common::profile_dir().join(format!("ros-closed-loop-{name}"));
    std::fs::create_dir_all(&dir).expect("output dir");
    let (world, map) = world_json::world(&scenario, TIMEOUT_S);
    let (world_path, map_path, result_path) = (dir.join("world.json"), dir.join("map.json"), dir.join("result.json"));
    std::fs::write(&world_path, world.to_string()).expect("world written");
    std::fs::write(&map_path, map.to_string()).expect("map written");
    let _ = std::fs::remove_file(&result_path);
    let status = common::with_bridge(name, &map_path, &dir)
        .arg(&python)
        .arg(common::ros_dir().join("robot_sim.py"))
        .args([&world_path, &result_path])
        .stderr(std::fs::File::create(dir.join("robot.log")).expect("robot log"))
        .status()
        .expect("the closed loop runs");
    let logs = || {
        let t = |f| common::log_tail(&dir, f, 30);
        format!("robot:\n{}\nbridge:\n{}\ndaemon:\n{}", t("robot.log"), t("bridge.log"), t("daemon.log"))
    };
    let result: Value = std::fs::read_to_string(&result_path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_else(|| panic!("no result ({status}); {}", logs()));
    assert!(
        status.success() && result["reached"] == true && result["contact"] == false,
        "{name}: {status}, {result}\n{}",
        logs()
    );
    result
}

/// One test for both scenes: the runs are real time, and run one at a time they leave the
/// machine's two cores to the planner, the bridge and the simulator of one run.
#[test]
fn an_rclpy_robot_reaches_the_goal_through_the_bridge_on_factory_and_factory_traffic() {
    for name in ["factory", "factory-traffic"] {
        let r = closed_loop(name);
        eprintln!(
            "{name}: goal in {} s, min clearance {} m, {} commands",
            r["time_s"], r["min_clearance_m"], r["cmd_count"]
        );
    }
}
