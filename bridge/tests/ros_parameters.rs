//! The bridge's settings through the ROS parameter services, from rclpy's parameter client
//! (`ros/params.py`): listed, read, a live one set, a start-only one and out-of-range or
//! wrongly typed values refused with their reason. Inside a network namespace of the test's own.

mod common;

use serde_json::Value;

#[test]
fn parameters_are_listed_read_set_and_refused_through_the_parameter_services() {
    let python = common::ros_python();
    let dir = common::profile_dir().join("ros-parameters");
    std::fs::create_dir_all(&dir).expect("output dir");
    let result_path = dir.join("result.json");
    let _ = std::fs::remove_file(&result_path);
    let status = common::with_bridge("factory", std::path::Path::new("-"), &dir)
        .arg(&python)
        .arg(common::ros_dir().join("params.py"))
        .arg("/cldnav_bridge")
        .arg(&result_path)
        .stderr(std::fs::File::create(dir.join("params.log")).expect("log"))
        .status()
        .expect("params.py runs");
    let result: Value =
        std::fs::read_to_string(&result_path).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or(Value::Null);
    assert!(
        status.success() && result["ok"] == true,
        "{status}\n{}\n{}\nbridge:\n{}",
        serde_json::to_string_pretty(&result).unwrap_or_default(),
        common::log_tail(&dir, "params.log", 30),
        common::log_tail(&dir, "bridge.log", 20)
    );
}
