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
use crate::planner::Plan;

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

/// Colour of a moving obstacle (its predicted footprints fade from it).
const MOVER_RGB: [f64; 3] = [0.95, 0.45, 0.05];

fn outline(o: &ConvexPolygon2, rgba: [f64; 4], thickness: f64) -> Value {
    line(LINE_LOOP, o.vertices().iter().map(|v| point(v.x, v.y)).collect(), rgba, thickness)
}

/// Every fifth plan step's prediction of each moving obstacle, alpha from 0.6 down to 0.1.
fn predicted(rec: &SolveRecord, plan: &Plan, mission: &Mission) -> Vec<Value> {
    let Some(state) = rec.state else { return Vec::new() };
    let lead = state.time_s - rec.obstacles_time_s.unwrap_or(state.time_s);
    let horizon = plan.controls.len().max(1);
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

/// The scene of one solve record whose plan is `plan`.
pub(crate) fn scene_update(rec: &SolveRecord, plan: &Plan, mission: &Mission) -> Value {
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
    let states = &plan.states;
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
            entity("predicted_obstacles", rec.stamp_ns, predicted(rec, plan, mission), vec![]),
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
        let scene = scene_update(&SolveRecord::new(&event, 400_000_000), &outcome.plan, m);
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
        let static_scene =
            scene_update(&SolveRecord { motions: Vec::new(), ..SolveRecord::new(&event, 0) }, &outcome.plan, m);
        let none =
            static_scene["entities"].as_array().unwrap().iter().find(|e| e["id"] == "predicted_obstacles").unwrap();
        assert!(none["lines"].as_array().unwrap().is_empty(), "a static scene predicts nothing");
    }
}
