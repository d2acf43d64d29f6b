//! Foxglove's well-known `foxglove.SceneUpdate`, JSON-encoded: obstacles (line loops), the robot
//! footprint at the planned poses (line loops), the planned path (line strip) and the sensors
//! (spheres), in frame `map`. Obstacles are drawn where they were at the solve (the record's
//! sample); a moving one, in orange, also at every fifth plan step as its recorded motion
//! predicts it there (the planner's own prediction, `ObstacleMotion::predict`), fading along the
//! horizon.

use serde_json::{json, Value};

use super::record::SolveRecord;
use crate::model::geometry::ConvexPolygon2;
use crate::model::motion::motion_of;
use crate::planner::mission::Mission;

/// The JSON schema of the subset of `foxglove.SceneUpdate` written here.
pub(crate) const SCENE_UPDATE_SCHEMA: &str = r##"{
  "title": "foxglove.SceneUpdate",
  "type": "object",
  "properties": {
    "deletions": { "type": "array", "items": { "type": "object" } },
    "entities": {
      "type": "array",
      "items": {
        "type": "object",
        "properties": {
          "timestamp": { "$ref": "#/$defs/time" },
          "frame_id": { "type": "string" },
          "id": { "type": "string" },
          "lifetime": { "$ref": "#/$defs/time" },
          "frame_locked": { "type": "boolean" },
          "metadata": { "type": "array", "items": { "type": "object" } },
          "arrows": { "type": "array" }, "cubes": { "type": "array" }, "cylinders": { "type": "array" },
          "triangles": { "type": "array" }, "texts": { "type": "array" }, "models": { "type": "array" },
          "spheres": { "type": "array", "items": { "type": "object", "properties": {
            "pose": { "$ref": "#/$defs/pose" }, "size": { "$ref": "#/$defs/vec3" }, "color": { "$ref": "#/$defs/color" } } } },
          "lines": { "type": "array", "items": { "type": "object", "properties": {
            "type": { "type": "integer" }, "pose": { "$ref": "#/$defs/pose" }, "thickness": { "type": "number" },
            "scale_invariant": { "type": "boolean" }, "points": { "type": "array", "items": { "$ref": "#/$defs/vec3" } },
            "color": { "$ref": "#/$defs/color" }, "colors": { "type": "array" }, "indices": { "type": "array" } } } }
        }
      }
    }
  },
  "$defs": {
    "time": { "type": "object", "properties": { "sec": { "type": "integer" }, "nsec": { "type": "integer" } } },
    "vec3": { "type": "object", "properties": { "x": { "type": "number" }, "y": { "type": "number" }, "z": { "type": "number" } } },
    "pose": { "type": "object", "properties": { "position": { "$ref": "#/$defs/vec3" },
      "orientation": { "type": "object", "properties": { "x": { "type": "number" }, "y": { "type": "number" }, "z": { "type": "number" }, "w": { "type": "number" } } } } },
    "color": { "type": "object", "properties": { "r": { "type": "number" }, "g": { "type": "number" }, "b": { "type": "number" }, "a": { "type": "number" } } }
  }
}"##;

const LINE_STRIP: u8 = 0;
const LINE_LOOP: u8 = 1;

fn point(x: f64, y: f64) -> Value {
    json!({ "x": x, "y": y, "z": 0.0 })
}

fn identity() -> Value {
    json!({ "position": point(0.0, 0.0), "orientation": { "x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0 } })
}

fn line(kind: u8, points: Vec<Value>, rgba: [f64; 4], thickness: f64) -> Value {
    json!({
        "type": kind, "pose": identity(), "thickness": thickness, "scale_invariant": false, "points": points,
        "color": { "r": rgba[0], "g": rgba[1], "b": rgba[2], "a": rgba[3] }, "colors": [], "indices": []
    })
}

fn entity(id: &str, stamp_ns: u64, lines: Vec<Value>, spheres: Vec<Value>) -> Value {
    json!({
        "timestamp": { "sec": stamp_ns / 1_000_000_000, "nsec": stamp_ns % 1_000_000_000 },
        "frame_id": "map", "id": id, "lifetime": { "sec": 0, "nsec": 0 }, "frame_locked": false, "metadata": [],
        "arrows": [], "cubes": [], "spheres": spheres, "cylinders": [], "lines": lines, "triangles": [],
        "texts": [], "models": []
    })
}

/// Colour of a moving obstacle (its predicted footprints fade from it).
const MOVER_RGB: [f64; 3] = [0.95, 0.45, 0.05];

fn outline(o: &ConvexPolygon2, rgba: [f64; 4], thickness: f64) -> Value {
    line(LINE_LOOP, o.vertices().iter().map(|v| point(v.x, v.y)).collect(), rgba, thickness)
}

/// Every fifth plan step's prediction of each moving obstacle, alpha from 0.6 down to 0.1.
fn predicted(rec: &SolveRecord, mission: &Mission) -> Vec<Value> {
    let Some(state) = rec.state else { return Vec::new() };
    let lead = state.time_s - rec.obstacles_time_s.unwrap_or(state.time_s);
    let horizon = rec.outcome.plan.controls.len().max(1);
    let mut out = Vec::new();
    for (i, o) in rec.obstacles.iter().enumerate() {
        let m = motion_of(&rec.motions, i);
        if !m.moves() {
            continue;
        }
        for h in (5..=horizon).step_by(5) {
            let dt = lead + h as f64 * mission.settings.step_s;
            let alpha = 0.6 - 0.5 * h as f64 / horizon as f64;
            out.push(outline(&m.predict(o, dt), [MOVER_RGB[0], MOVER_RGB[1], MOVER_RGB[2], alpha], 0.02));
        }
    }
    out
}

/// The scene of one solve record.
pub(crate) fn scene_update(rec: &SolveRecord, mission: &Mission) -> Value {
    let obstacles: Vec<Value> = rec
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| {
            if motion_of(&rec.motions, i).moves() {
                outline(o, [MOVER_RGB[0], MOVER_RGB[1], MOVER_RGB[2], 1.0], 0.04)
            } else {
                outline(o, [0.1, 0.1, 0.1, 1.0], 0.04)
            }
        })
        .collect();
    let states = &rec.outcome.plan.states;
    let path = line(LINE_STRIP, states.iter().map(|s| point(s[0], s[1])).collect(), [0.1, 0.3, 0.9, 1.0], 0.03);
    let footprints: Vec<Value> = states
        .iter()
        .step_by(5)
        .map(|s| {
            let pose = crate::model::geometry::Pose2::new(s[0], s[1], s[2]);
            let pts =
                mission.robot.footprint.vertices().iter().map(|v| pose.apply(*v)).map(|p| point(p.x, p.y)).collect();
            line(LINE_LOOP, pts, [0.95, 0.8, 0.1, 1.0], 0.02)
        })
        .collect();
    let sensors: Vec<Value> = mission
        .sensors
        .iter()
        .map(|s| {
            json!({ "pose": { "position": point(s.position.x, s.position.y), "orientation": { "x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0 } },
                    "size": { "x": 0.3, "y": 0.3, "z": 0.3 }, "color": { "r": 0.9, "g": 0.1, "b": 0.1, "a": 1.0 } })
        })
        .collect();
    let mut reference = vec![];
    if !mission.reference.is_empty() {
        reference.push(line(
            LINE_STRIP,
            mission.reference.iter().map(|p| point(p.x, p.y)).collect(),
            [0.1, 0.7, 0.2, 1.0],
            0.02,
        ));
    }
    json!({
        "deletions": [],
        "entities": [
            entity("obstacles", rec.stamp_ns, obstacles, vec![]),
            entity("predicted_obstacles", rec.stamp_ns, predicted(rec, mission), vec![]),
            entity("plan", rec.stamp_ns, [vec![path], footprints].concat(), vec![]),
            entity("sensors", rec.stamp_ns, reference, sensors),
        ]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Vec2;
    use crate::model::motion::ObstacleMotion;
    use crate::planner::{Planner, RobotState, Snapshot, WarmStart};
    use crate::scenario::Scenario;
    use crate::trace::SolveEvent;

    /// The factory's first solve with the crate moving at (0.5, 0) m/s, recorded 0.4 s after
    /// the obstacles were sampled.
    #[test]
    fn a_mover_is_drawn_where_it_is_and_faded_where_it_is_predicted() {
        let sc = Scenario::load("factory").unwrap();
        let m = &sc.mission;
        let ledger = m.empty_ledger();
        let state = RobotState { time_s: 0.4, ..sc.start_state() };
        let mut motions = vec![ObstacleMotion::STATIC; sc.obstacles.len()];
        motions[0].velocity = Vec2::new(0.5, 0.0);
        let snap = Snapshot::new(state, &sc.obstacles, m, &ledger).with_motions(&motions, 0.0);
        let mut warm = WarmStart::default();
        let outcome = Planner::new().plan(&snap, &mut warm);
        let event = SolveEvent {
            state: Some(state),
            obstacles: &sc.obstacles,
            motions: &motions,
            obstacles_time_s: 0.0,
            mission: m,
            config_version: 1,
            ledger: &ledger,
            warm: warm.state(),
            outcome: &outcome,
            plan_sequence: 1,
            state_sequence: 1,
        };
        let scene = scene_update(&SolveRecord::new(&event, 400_000_000), m);
        let entities = scene["entities"].as_array().unwrap();
        let predicted = entities.iter().find(|e| e["id"] == "predicted_obstacles").unwrap();
        let lines = predicted["lines"].as_array().unwrap();
        assert_eq!(lines.len(), m.settings.horizon / 5, "one outline every fifth step, the crate only");
        // Step 5 is 0.4 + 5 T0 = 1.4 s after the sample: the crate 0.7 m further along x.
        let xs: Vec<f64> = lines[0]["points"].as_array().unwrap().iter().map(|p| p["x"].as_f64().unwrap()).collect();
        let x0: Vec<f64> = sc.obstacles[0].vertices().iter().map(|v| v.x).collect();
        let min = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!((min(&xs) - min(&x0) - 0.7).abs() < 1e-9, "{xs:?}");
        let alphas: Vec<f64> = lines.iter().map(|l| l["color"]["a"].as_f64().unwrap()).collect();
        assert!(alphas.windows(2).all(|w| w[1] < w[0]), "fading along the horizon: {alphas:?}");
        let obstacles = entities.iter().find(|e| e["id"] == "obstacles").unwrap()["lines"].as_array().unwrap().clone();
        assert_ne!(obstacles[0]["color"], obstacles[1]["color"], "the mover in its own colour");
        let static_scene = scene_update(&SolveRecord { motions: Vec::new(), ..SolveRecord::new(&event, 0) }, m);
        let none =
            static_scene["entities"].as_array().unwrap().iter().find(|e| e["id"] == "predicted_obstacles").unwrap();
        assert!(none["lines"].as_array().unwrap().is_empty(), "a static scene predicts nothing");
    }
}
