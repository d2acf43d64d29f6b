//! The bridge against a real ROS 2 implementation: an rclpy robot simulator (Fast DDS from the
//! ROS 2 Kilted wheels) publishes odometry and a laser scan ray-cast from the true world, movers
//! included, sends its goal on `/goal_pose`, integrates the unicycle exactly from `/cmd_vel`, and
//! must reach the goal with no contact; the bridge talks to a real daemon over iceoryx2. Every
//! process runs inside a network namespace of the test's own.

mod common;

use common::closed_loop;

/// Seconds the simulator may take before it gives up (the runs take about 30 s).
const TIMEOUT_S: f64 = 90.0;
/// The goal sent on `/goal_pose`: not the scenario's (19, 5), so that the robot gets there only
/// if the bridge's route reached the daemon. The first static obstacle (the crate across the
/// straight line) is left out of the bridge's map: only the scan shows it.
const GOAL: [f64; 2] = [18.0, 2.5];

fn closed_loop(name: &str) -> serde_json::Value {
    let run = closed_loop::run("ros-closed-loop", name, GOAL, 1, TIMEOUT_S);
    let result = &run.result;
    assert!(!result.is_null(), "no result ({}); {}", run.status, run.logs());
    assert!(
        run.status.success() && result["reached"] == true && result["contact"] == false,
        "{name}: {}, {result}\n{}",
        run.status,
        run.logs()
    );
    // The simulator publishes its goal again after 2 s without motion: the first sample can be
    // lost to discovery (Fast DDS's writer matched the bridge's reader before the reader knew the
    // writer; its repair waits for the writer's heartbeat, 3 s). One route, nothing refused.
    let bridge = std::fs::read_to_string(run.dir.join("bridge.log")).unwrap_or_default();
    let routes = bridge.lines().filter(|l| l.contains("route set:")).count();
    assert_eq!(routes, 1, "{name}: the goal made {routes} routes: {result}\n{}", run.logs());
    let stop = run.bridge_stop_line().unwrap_or_else(|| panic!("no clean stop in the bridge's log:\n{}", run.logs()));
    assert!(stop.contains(" refused=0") && !stop.contains(" scans=0"), "{stop}");
    run.result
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
