//! The rclpy robot simulator's world (`ros/robot_sim.py`) and the bridge's map, from a scenario:
//! the static polygons, and each mover's polygon every 50 ms for the run's length.

use cldnav::scenario::Scenario;
use cldnav::sim::world::World;
use serde_json::{json, Value};

/// Seconds between two rows of a mover's table.
const TABLE_DT: f64 = 0.05;

fn vertices(p: &cldnav::model::geometry::ConvexPolygon2) -> Value {
    json!(p.vertices().iter().map(|v| [v.x, v.y]).collect::<Vec<_>>())
}

/// The simulator's world for a run of at most `timeout_s` to `goal`, and the bridge's map: the
/// static polygons but the first `unmapped` (those only the scan shows the bridge).
pub fn world(scenario: &Scenario, timeout_s: f64, goal: [f64; 2], unmapped: usize) -> (Value, Value) {
    let w = World::new(scenario);
    let still: Vec<Value> = scenario
        .obstacles
        .iter()
        .zip(&scenario.movers)
        .filter(|(_, m)| m.is_none())
        .map(|(o, _)| vertices(o))
        .collect();
    let rows = (timeout_s / TABLE_DT) as usize + 1;
    let movers: Vec<Value> = (0..scenario.obstacles.len())
        .filter(|&i| scenario.movers[i].is_some())
        .map(|i| {
            let table: Vec<Value> =
                (0..rows).filter_map(|k| w.obstacle_at(i, k as f64 * TABLE_DT)).map(|p| vertices(&p)).collect();
            json!({ "polygons": table })
        })
        .collect();
    let m = &scenario.mission;
    let world = json!({
        "frame_id": "map", "base_frame": "base_link", "laser_frame": "base_scan",
        "table_dt": TABLE_DT,
        "static": still,
        "movers": movers,
        "start": scenario.start,
        "goal": [goal[0], goal[1], 0.0],
        "goal_tolerance_m": m.goal_tolerance,
        "footprint": vertices(&m.robot.footprint),
        "lidar": { "beams": 720, "range_max": 30.0, "range_sigma": 0.01, "rate_hz": 10.0 },
        "odom_rate_hz": 50.0,
        "timeout_s": timeout_s,
        "cmd_timeout_s": 0.5,
    });
    let map = &still[unmapped.min(still.len())..];
    (world, json!({ "frame_id": "map", "polygons": map }))
}
