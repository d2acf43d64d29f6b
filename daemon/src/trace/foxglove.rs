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
