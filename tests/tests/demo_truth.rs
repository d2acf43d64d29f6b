//! `cldnav demo` credits data on the scenario's true channel, as `cldnav sim` does: a `[truth]`
//! override that weakens one sensor's channel lowers that sensor's data in the demo's summary
//! and leaves the other sensor's (the daemon plans with the planner's model in both runs).
//!
//! The demo starts its own daemon under a prefix made of its process id, so runs never share
//! services.

use std::path::{Path, PathBuf};

use cldnav_tests::{run, unique_prefix, FACTORY_TOML};

/// s2 weaker than the planner's model everywhere on the floor: 10 dB at 1 m, a steeper decay, no
/// line-of-sight-only regions.
const WEAKER_S2: &str = "[[truth.sensors]]\nname = \"s2\"\nloss = { beta_db = -40.0, alpha = 3.2 }\nregions = []\n";

/// Runs `cldnav demo --fast --no-trace` on `scenario`, writing into `out`; returns the bits per
/// sensor of its summary.json.
fn demo_data(scenario: &Path, out: &Path) -> Vec<(String, f64)> {
    let output = run(&[
        "demo",
        "--scenario",
        scenario.to_str().expect("utf-8 path"),
        "--fast",
        "--no-trace",
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(
        output.status.success(),
        "demo failed ({}): {}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json written");
    let summary: serde_json::Value = serde_json::from_str(&text).expect("summary.json is JSON");
    assert_eq!(summary["end"], "goal", "{text}");
    summary["data_bits"]
        .as_array()
        .expect("data_bits is a list")
        .iter()
        .map(|pair| {
            let name = pair[0].as_str().expect("sensor name").to_string();
            (name, pair[1].as_f64().expect("bits"))
        })
        .collect()
}

fn bits_of(data: &[(String, f64)], sensor: &str) -> f64 {
    data.iter().find(|(n, _)| n == sensor).map(|(_, b)| *b).unwrap_or_else(|| panic!("no {sensor} in {data:?}"))
}

#[test]
fn a_truth_override_changes_the_demos_data_as_it_changes_sims() {
    let dir: PathBuf = std::env::temp_dir().join(unique_prefix("demo-truth"));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let model_path = dir.join("model.toml");
    let truth_path = dir.join("truth.toml");
    std::fs::write(&model_path, FACTORY_TOML).expect("write scenario");
    std::fs::write(&truth_path, format!("{FACTORY_TOML}\n{WEAKER_S2}")).expect("write scenario");

    let model = demo_data(&model_path, &dir.join("model"));
    let truth = demo_data(&truth_path, &dir.join("truth"));
    let (s1_model, s1_truth) = (bits_of(&model, "s1"), bits_of(&truth, "s1"));
    let (s2_model, s2_truth) = (bits_of(&model, "s2"), bits_of(&truth, "s2"));
    println!("s1: {s1_model:.4e} / {s1_truth:.4e} bits, s2: {s2_model:.4e} / {s2_truth:.4e} bits (model / truth)");
    assert!(s2_model > 0.0 && s1_model > 0.0);
    assert!(
        (s1_truth / s1_model - 1.0).abs() < 0.05,
        "s1 is not overridden and the daemon plans the same path: {s1_truth} vs {s1_model}"
    );
    assert!(s2_truth < 0.9 * s2_model, "a weaker true channel delivers less: {s2_truth} vs {s2_model}");
    let _ = std::fs::remove_dir_all(&dir);
}
