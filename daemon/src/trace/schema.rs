//! The JSON schemas of the trace's own channels (`/cldnav/solve`, `/cldnav/config`,
//! `/cldnav/trace_stats`), derived from the serialized Rust types with schemars so that they
//! cannot drift from what the writer writes.
//!
//! Decisions (docs/traces.md has the reasons at length):
//! - **draft-07**, subschemas inlined (no `$ref`): what Foxglove's own SDK emits for its JSON
//!   channels, so the app reads it; the draft is named in each schema's `$schema`.
//! - **The serialized form** (schemars' serialize contract): a field is required unless serde
//!   skips it (`skip_serializing_if`), an `Option` is "value or null", `PlanStatus` is
//!   `{"status": .., "reason": ..}` with the statuses as constants, nalgebra vectors `[x, y]`.
//! - **Closed objects** (`additionalProperties: false` on every struct): serde's `Serialize`
//!   writes exactly the declared fields and never another, and a file's schema describes that
//!   file's messages; a newer writer with a new field writes its own, newer schema.
//! - **Non-finite numbers**: serde_json writes NaN and infinities as `null`. The fields the planner
//!   fills with them by design (`predicted_merit` and `surrogate_gap` of a failed solve, the
//!   clearance without obstacles) are declared "number or null"; everywhere else `null` is
//!   refused, so a non-finite number where none belongs fails validation.

use schemars::generate::SchemaSettings;
use schemars::JsonSchema;
use serde_json::Value;

use super::record::{ConfigRecord, SolveRecord, TraceStats};

/// The schema of `T`'s serialized form, titled `title`, as JSON bytes.
fn schema_of<T: JsonSchema>(title: &str) -> Result<Vec<u8>, serde_json::Error> {
    let generator = SchemaSettings::draft07()
        .for_serialize()
        .with(|s| {
            s.inline_subschemas = true;
        })
        .into_generator();
    let mut schema = generator.into_root_schema_for::<T>().to_value();
    close_objects(&mut schema);
    if let Value::Object(map) = &mut schema {
        map.insert("title".into(), Value::String(title.into()));
    }
    serde_json::to_vec(&schema)
}

/// Sets `additionalProperties: false` on every object schema with declared properties that
/// does not say otherwise.
fn close_objects(schema: &mut Value) {
    match schema {
        Value::Object(map) => {
            if map.contains_key("properties") && !map.contains_key("additionalProperties") {
                map.insert("additionalProperties".into(), Value::Bool(false));
            }
            map.values_mut().for_each(close_objects);
        }
        Value::Array(items) => items.iter_mut().for_each(close_objects),
        _ => {}
    }
}

/// The schema of `/cldnav/solve` (`cldnav.Solve`).
pub(crate) fn solve() -> Result<Vec<u8>, serde_json::Error> {
    schema_of::<SolveRecord>("cldnav.Solve")
}

/// The schema of `/cldnav/config` (`cldnav.Config`).
pub(crate) fn config() -> Result<Vec<u8>, serde_json::Error> {
    schema_of::<ConfigRecord>("cldnav.Config")
}

/// The schema of `/cldnav/trace_stats` (`cldnav.TraceStats`).
pub(crate) fn stats() -> Result<Vec<u8>, serde_json::Error> {
    schema_of::<TraceStats>("cldnav.TraceStats")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parsed(bytes: Result<Vec<u8>, serde_json::Error>) -> Value {
        serde_json::from_slice(&bytes.unwrap()).unwrap()
    }

    /// The string constants a schema admits (its `const`s and `enum`s, at any depth).
    fn names(schema: &Value) -> Vec<String> {
        let mut out = Vec::new();
        match schema {
            Value::Object(map) => {
                out.extend(map.get("const").and_then(Value::as_str).map(str::to_string));
                if let Some(Value::Array(values)) = map.get("enum") {
                    out.extend(values.iter().filter_map(Value::as_str).map(str::to_string));
                }
                map.iter().filter(|(k, _)| *k != "const" && *k != "enum").for_each(|(_, v)| out.extend(names(v)));
            }
            Value::Array(items) => items.iter().for_each(|v| out.extend(names(v))),
            _ => {}
        }
        out
    }

    #[test]
    fn solve_schema_states_the_serialized_form() {
        let s = parsed(solve());
        assert_eq!(s["$schema"], "http://json-schema.org/draft-07/schema#");
        assert_eq!(s["title"], "cldnav.Solve");
        assert_eq!(s["additionalProperties"], false);
        let text = s.to_string();
        assert!(!text.contains("$ref"), "subschemas are inlined");
        let required: Vec<&str> = s["required"].as_array().unwrap().iter().filter_map(Value::as_str).collect();
        for field in ["plan_sequence", "state", "obstacles", "ledger", "warm", "brief"] {
            assert!(required.contains(&field), "{field} is always written");
        }
        assert!(!required.contains(&"outcome"), "the full outcome is written where the policy keeps it");
        assert!(!required.contains(&"warm_controls_from"));
        let brief: Vec<&str> =
            s["properties"]["brief"]["required"].as_array().unwrap().iter().filter_map(Value::as_str).collect();
        for field in [
            "status",
            "progress",
            "objective",
            "mm_iterations",
            "ip_iterations",
            "solve_ms",
            "deadline",
            "min_clearance_m",
            "plan_digest",
        ] {
            assert!(brief.contains(&field), "brief.{field} is always written");
        }
        // Every status name appears as a constant of the tagged enum.
        for status in ["Ok", "Degraded", "Infeasible", "Unsafe", "InCollision", "BadInput", "Stalled", "Escape"] {
            assert!(text.contains(&format!("\"{status}\"")), "{status} missing");
        }
        let objective = &s["properties"]["outcome"]["properties"]["diagnostics"]["properties"]["objective"];
        let required: Vec<&str> = objective["required"].as_array().unwrap().iter().filter_map(Value::as_str).collect();
        assert!(required.contains(&"total") && !required.contains(&"other"), "other is skipped while zero");
        // The seed is one of its names, in `seed` and in every entry of `seeds`.
        let diagnostics = &s["properties"]["outcome"]["properties"]["diagnostics"]["properties"];
        let seed_names = names(&diagnostics["seed"]);
        assert!(
            seed_names.contains(&"warm-brake".to_string()) && seed_names.contains(&String::new()),
            "{seed_names:?}"
        );
        assert_eq!(seed_names.len(), 12, "{seed_names:?}");
        assert_eq!(names(&diagnostics["seeds"]["items"]["items"][0]), seed_names);
        let obstacle = &s["properties"]["obstacles"]["items"];
        assert_eq!(obstacle["minItems"], 3);
        assert_eq!(obstacle["items"]["minItems"], 2);
        assert_eq!(obstacle["items"]["maxItems"], 2);
    }

    #[test]
    fn config_and_stats_schemas_are_closed_objects() {
        let c = parsed(config());
        assert_eq!(c["title"], "cldnav.Config");
        assert_eq!(c["properties"]["mission"]["additionalProperties"], false);
        let t = parsed(stats());
        assert_eq!(t["title"], "cldnav.TraceStats");
        assert_eq!(t["required"].as_array().map(Vec::len), Some(6));
    }
}
