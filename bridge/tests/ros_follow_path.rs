//! Nav2's FollowPath served by the bridge, from a Rust action client (examples/follow_path.rs):
//! a path into an obstacle ends with Nav2's INVALID_PATH, a canceled goal ends canceled, and a
//! path to the goal ends succeeded with the rclpy robot at the goal, no contact. Every process
//! runs inside a network namespace of the test's own.

mod common;

use cldnav::scenario::Scenario;
use serde_json::Value;

fn flat(points: &[[f64; 2]]) -> String {
    points.iter().flat_map(|p| [p[0].to_string(), p[1].to_string()]).collect::<Vec<_>>().join(",")
}

#[test]
fn follow_path_succeeds_cancels_and_refuses_a_path_into_an_obstacle() {
    let name = "factory";
    let scenario = Scenario::load(name).expect("built-in scenario");
    let python = common::ros_python();
    let dir = common::profile_dir().join("ros-follow-path");
    std::fs::create_dir_all(&dir).expect("output dir");
    let goal = scenario.mission.goal();
    let (world, map) = common::world::world(&scenario, 120.0, [goal.x, goal.y], 0);
    let (world_path, map_path, result_path) = (dir.join("world.json"), dir.join("map.json"), dir.join("result.json"));
    std::fs::write(&world_path, world.to_string()).expect("world written");
    std::fs::write(&map_path, map.to_string()).expect("map written");
    for f in ["result.json", "fp-bad.json", "fp-cancel.json", "fp-good.json"] {
        let _ = std::fs::remove_file(dir.join(f));
    }
    let start = scenario.start;
    // Ends in the crate, [3.4, 4.6] x [4.7, 5.7].
    let bad = flat(&[[start[0], start[1]], [4.0, 5.2]]);
    let good = flat(&[[start[0] + 0.5, start[1]], [goal.x, goal.y]]);
    let status = common::with_bridge(name, &map_path, &dir)
        .arg(common::ros_dir().join("follow_path.sh"))
        .arg(&python)
        .arg(common::profile_dir().join("examples/follow_path"))
        .args([&world_path, &result_path, &dir])
        .args([&bad, &good])
        .status()
        .expect("the FollowPath run runs");
    let read = |f: &str| -> Value {
        std::fs::read_to_string(dir.join(f)).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or(Value::Null)
    };
    let context = || {
        let t = |f| common::log_tail(&dir, f, 20);
        format!(
            "clients:\n{}\n{}\n{}\nbridge:\n{}",
            t("fp-bad.log"),
            t("fp-cancel.log"),
            t("fp-good.log"),
            t("bridge.log")
        )
    };
    let (bad, cancel, good, result) =
        (read("fp-bad.json"), read("fp-cancel.json"), read("fp-good.json"), read("result.json"));
    assert_eq!(
        (bad["status"].as_str(), bad["error_code"].as_u64()),
        (Some("Aborted"), Some(103)),
        "{bad}\n{}",
        context()
    );
    assert!(bad["error_msg"].as_str().unwrap_or("").contains("inside an obstacle"), "{bad}");
    assert_eq!(cancel["status"].as_str(), Some("Canceled"), "{cancel}\n{}", context());
    assert_eq!(
        (good["status"].as_str(), good["error_code"].as_u64()),
        (Some("Succeeded"), Some(0)),
        "{good}\n{}",
        context()
    );
    assert!(good["feedbacks"].as_u64().unwrap_or(0) > 10, "{good}");
    assert!(
        status.success() && result["reached"] == true && result["contact"] == false,
        "{status} {result}\n{}",
        context()
    );
}
