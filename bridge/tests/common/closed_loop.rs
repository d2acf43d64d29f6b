//! One closed loop of the rclpy robot simulator (`ros/robot_sim.py`) through the bridge and a
//! daemon, inside a network namespace of its own: the closed-loop test asserts on it and the
//! latency benchmark reads the bridge's figures off it.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::ExitStatus;

use cldnav::scenario::Scenario;
use serde_json::Value;

/// What one run left: the simulator's status and result, and where its logs are.
pub struct Run {
    /// The simulator's exit status.
    pub status: ExitStatus,
    /// Its result file (`Value::Null` when it wrote none).
    pub result: Value,
    /// The folder of `robot.log`, `bridge.log` and `daemon.log`.
    pub dir: PathBuf,
}

impl Run {
    /// The tails of the three logs, for a failure's message.
    pub fn logs(&self) -> String {
        let t = |f| super::log_tail(&self.dir, f, 30);
        format!("robot:\n{}\nbridge:\n{}\ndaemon:\n{}", t("robot.log"), t("bridge.log"), t("daemon.log"))
    }

    /// The bridge's last log line, written as it stops: its counters and added latency.
    pub fn bridge_stop_line(&self) -> Option<String> {
        let text = std::fs::read_to_string(self.dir.join("bridge.log")).ok()?;
        text.lines().find(|l| l.contains("stopping: zero cmd_vel sent")).map(str::to_string)
    }
}

/// The built-in scenario `name`'s goal.
pub fn scenario_goal(name: &str) -> [f64; 2] {
    let g = Scenario::load(name).expect("built-in scenario").mission.goal();
    [g.x, g.y]
}

/// Runs the robot on scenario `name` to `goal` for at most `timeout_s`, the first `unmapped`
/// static obstacles left off the bridge's map; logs under `target/<profile>/<tag>-<name>`.
pub fn run(tag: &str, name: &str, goal: [f64; 2], unmapped: usize, timeout_s: f64) -> Run {
    let scenario = Scenario::load(name).expect("built-in scenario");
    let python = super::ros_python();
    let dir = super::profile_dir().join(format!("{tag}-{name}"));
    std::fs::create_dir_all(&dir).expect("output dir");
    let (world, map) = super::world::world(&scenario, timeout_s, goal, unmapped);
    let (world_path, map_path, result_path) = (dir.join("world.json"), dir.join("map.json"), dir.join("result.json"));
    std::fs::write(&world_path, world.to_string()).expect("world written");
    std::fs::write(&map_path, map.to_string()).expect("map written");
    let _ = std::fs::remove_file(&result_path);
    let status = super::with_bridge(name, &map_path, &dir)
        .arg(&python)
        .arg(super::ros_dir().join("robot_sim.py"))
        .args([&world_path, &result_path])
        .stderr(std::fs::File::create(dir.join("robot.log")).expect("robot log"))
        .status()
        .expect("the closed loop runs");
    let result =
        std::fs::read_to_string(&result_path).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or(Value::Null);
    Run { status, result, dir }
}
