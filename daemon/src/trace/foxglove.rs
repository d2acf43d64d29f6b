//! Foxglove's well-known `foxglove.SceneUpdate`, JSON-encoded: obstacles (line loops), the robot
//! footprint at the planned poses (line loops), the planned path (line strip) and the sensors
//! (spheres), in frame `map`.

use serde_json::{json, Value};

use super::record::SolveRecord;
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

/// The scene of one solve record.
pub(crate) fn scene_update(rec: &SolveRecord, mission: &Mission) -> Value {
    let obstacles: Vec<Value> = rec
        .obstacles
        .iter()
        .map(|o| line(LINE_LOOP, o.vertices().iter().map(|v| point(v.x, v.y)).collect(), [0.1, 0.1, 0.1, 1.0], 0.04))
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
            entity("plan", rec.stamp_ns, [vec![path], footprints].concat(), vec![]),
            entity("sensors", rec.stamp_ns, reference, sensors),
        ]
    })
}
