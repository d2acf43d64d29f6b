//! `cldnav solve` as a separate process: its JSON output, and a clear error naming the field for
//! every kind of bad scenario.

use cldnav_tests::{run, FACTORY_TOML};

fn write_scenario(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("cldnav-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Replaces exactly one occurrence of `from` in the factory scenario.
fn factory_with(from: &str, to: &str) -> String {
    assert_eq!(FACTORY_TOML.matches(from).count(), 1, "`{from}` must occur once in factory.toml");
    FACTORY_TOML.replacen(from, to, 1)
}

fn solve_error(name: &str, text: &str) -> String {
    let path = write_scenario(name, text);
    let out = run(&["solve", "--scenario", path.to_str().unwrap()]);
    assert!(!out.status.success(), "{name}: must fail, printed {}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!err.contains("panicked"), "{name}: panicked: {err}");
    err
}

#[test]
fn solve_json_has_the_documented_fields() {
    let out = run(&["solve", "--scenario", "factory", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert!(matches!(v["status"].as_str(), Some("ok" | "degraded")), "{}", v["status"]);
    assert!(v["solve_ms"].as_f64().unwrap() > 0.0);
    assert!(v["mm_iterations"].as_u64().unwrap() >= 1);
    for k in ["c0", "c1", "c2", "c3", "total"] {
        assert!(v["objective"][k].is_number(), "objective.{k}");
    }
    let states = v["states"].as_array().unwrap();
    assert_eq!(states.len(), 21);
    assert_eq!(states[0].as_array().unwrap().len(), 3);
    assert_eq!(v["controls"].as_array().unwrap().len(), 20);
    let clearance = v["clearance_m"].as_array().unwrap();
    assert_eq!(clearance.len(), 20);
    assert!(clearance.iter().all(|c| c.as_f64().unwrap() >= 0.1));
    let rates = v["rate_bps_hz"].as_object().unwrap();
    assert_eq!(rates.len(), 2);
    assert_eq!(rates["s1"].as_array().unwrap().len(), 20);
}

#[test]
fn every_scheme_solves_from_the_command_line() {
    for scheme in ["cld", "rda-commu", "rda", "obca", "pmm-commu"] {
        let out = run(&["solve", "--scheme", scheme]);
        assert!(out.status.success(), "{scheme}: {}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains(&format!("scheme {scheme}")), "{text}");
    }
    let out = run(&["solve", "--scheme", "teleport"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown scheme"));
}

#[test]
fn bad_scenarios_fail_with_the_field_named() {
    let cases: &[(&str, String, &[&str])] = &[
        (
            "nonconvex",
            factory_with(
                "[[3.4, 4.7], [4.6, 4.7], [4.6, 5.7], [3.4, 5.7]]",
                "[[3.4, 4.7], [4.6, 4.7], [4.0, 5.0], [4.6, 5.7], [3.4, 5.7]]",
            ),
            &["obstacles[0].vertices", "not convex"],
        ),
        (
            "degenerate",
            factory_with("[[6.8, 4.2], [8.0, 4.0], [7.4, 5.3]]", "[[6.8, 4.2], [8.0, 4.0], [9.2, 3.8]]"),
            &["obstacles[1].vertices", "degenerate"],
        ),
        ("nan", factory_with("d_max = 0.5", "d_max = nan"), &["planner.d_max", "finite"]),
        (
            "infinite",
            factory_with("position = [7.0, 8.6]", "position = [inf, 8.6]"),
            &["sensors[0].position", "finite"],
        ),
        (
            "sensor-in-obstacle",
            factory_with("position = [12.0, 1.2]", "position = [11.0, 2.5]"),
            &["sensors[1].position", "machine"],
        ),
        (
            "start-in-collision",
            factory_with("start = [1.0, 5.0, 0.0]", "start = [4.0, 5.0, 0.0]"),
            &["mission.start", "crate"],
        ),
        ("horizon-zero", factory_with("horizon = 20", "horizon = 0"), &["planner.horizon"]),
        ("missing-field", factory_with("nominal_speed = 0.8         # m/s\n", ""), &["nominal_speed"]),
        ("unknown-model", factory_with("model = \"svm\"", "model = \"rnn\""), &["sensors[1].model", "rnn"]),
        (
            "bad-exponent",
            factory_with("loss = { beta_db = -38.0, alpha = 3.2 }", "loss = { beta_db = -38.0, alpha = 0.5 }"),
            &["sensors[1].regions[0].loss.alpha"],
        ),
        ("not-toml", "this is [not toml".to_string(), &["not valid"]),
    ];
    for (name, text, needles) in cases {
        let err = solve_error(name, text);
        for n in *needles {
            assert!(err.contains(n), "{name}: error does not mention `{n}`: {err}");
        }
    }
    let out = run(&["solve", "--scenario", "/nonexistent/scenario.toml"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read scenario"));
}
