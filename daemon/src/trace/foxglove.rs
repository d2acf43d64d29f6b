//! Foxglove's well-known `foxglove.SceneUpdate`, JSON-encoded: obstacles (line loops), the robot
//! footprint at the planned poses (line loops), the planned path (line strip) and the sensors
//! (spheres), in frame `map`.

use serde_json::{json, Value};

use super::record::SolveRecord;
use crate::planner::mission::Mission;

/// The JSON schema of `foxglove.SceneUpdate` as this file writes it, built here (inlined, no
/// `$ref`, which Foxglove does not resolve in every version) and written into every trace.
///
/// It is Foxglove's published schema (foxglove-sdk `schemas/jsonschema/SceneUpdate.json`)
/// narrowed to what `scene_update` writes: the same required fields, types and ranges for the
/// entity, line and sphere primitives we use, the primitive kinds we never write (arrows, cubes,
/// cylinders, triangles, texts, models) and deletions held to empty arrays, and every object
/// closed. A message valid against this schema is therefore valid against the published one
/// (checked against the published file, docs/traces.md).
pub(crate) fn scene_update_schema() -> Value {
    let number = json!({ "type": "number" });
    let object = |props: Value, required: &[&str]| json!({ "type": "object", "properties": props, "required": required, "additionalProperties": false });
    let xyz = object(json!({ "x": number, "y": number, "z": number }), &["x", "y", "z"]);
    let quaternion = object(json!({ "x": number, "y": number, "z": number, "w": number }), &["x", "y", "z", "w"]);
    let color = object(json!({ "r": number, "g": number, "b": number, "a": number }), &["r", "g", "b", "a"]);
    let pose = object(json!({ "position": xyz, "orientation": quaternion }), &["position", "orientation"]);
    let nsec = json!({ "type": "integer", "minimum": 0, "maximum": 999_999_999 });
    let time = object(json!({ "sec": { "type": "integer", "minimum": 0 }, "nsec": nsec }), &["sec", "nsec"]);
    let duration = object(json!({ "sec": { "type": "integer" }, "nsec": nsec }), &["sec", "nsec"]);
    let array = |items: Value| json!({ "type": "array", "items": items });
    let none = json!({ "type": "array", "maxItems": 0 });
    let line_type = json!({ "oneOf": [
        { "title": "LINE_STRIP", "const": LINE_STRIP }, { "title": "LINE_LOOP", "const": LINE_LOOP },
        { "title": "LINE_LIST", "const": 2 } ] });
    let line = object(
        json!({ "type": line_type, "pose": pose, "thickness": number, "scale_invariant": { "type": "boolean" },
                "points": array(xyz.clone()), "color": color, "colors": array(color.clone()),
                "indices": array(json!({ "type": "integer", "minimum": 0 })) }),
        &["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"],
    );
    let sphere = object(json!({ "pose": pose, "size": xyz, "color": color }), &["pose", "size", "color"]);
    let key_value = object(json!({ "key": { "type": "string" }, "value": { "type": "string" } }), &["key", "value"]);
    let entity = object(
        json!({ "timestamp": time, "frame_id": { "type": "string" }, "id": { "type": "string" },
                "lifetime": duration, "frame_locked": { "type": "boolean" }, "metadata": array(key_value),
                "arrows": none, "cubes": none, "spheres": array(sphere), "cylinders": none, "lines": array(line),
                "triangles": none, "texts": none, "models": none }),
        &[
            "timestamp",
            "frame_id",
            "id",
            "lifetime",
            "frame_locked",
            "metadata",
            "arrows",
            "cubes",
            "spheres",
            "cylinders",
            "lines",
            "triangles",
            "texts",
            "models",
        ],
    );
    let mut schema = object(json!({ "deletions": none, "entities": array(entity) }), &["deletions", "entities"]);
    if let Value::Object(map) = &mut schema {
        map.insert("$schema".into(), json!("http://json-schema.org/draft-07/schema#"));
        map.insert("title".into(), json!("foxglove.SceneUpdate"));
    }
    schema
}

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
