//! `cldnav sim` as a separate process: the files of a comparison and of a sweep, and clear
//! errors for bad arguments.

use cldnav_tests::{run, FACTORY_TOML};

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("cldnav-cli-sim-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The factory scene with the goal moved to x = 8.6 m: a shorter mission for the CLI tests.
fn short_factory(dir: &std::path::Path) -> String {
    let from = "goal = [19.0, 5.0]";
    assert_eq!(FACTORY_TOML.matches(from).count(), 1);
    let path = dir.join("short.toml");
    std::fs::write(&path, FACTORY_TOML.replacen(from, "goal = [8.6, 5.0]", 1)).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn a_comparison_writes_its_files() {
    let dir = temp_dir("compare");
    let scenario = short_factory(&dir);
    let out = dir.join("out");
    let o = run(&["sim", "--scenario", &scenario, "--scheme", "cld", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["summary.json", "summary.md", "trajectories.svg", "trajectories.png", "data.png", "errors.png"] {
        assert!(out.join(f).metadata().map(|m| m.len() > 500).unwrap_or(false), "{f} missing or empty");
    }
    let png = std::fs::read(out.join("trajectories.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = std::fs::read_to_string(out.join("trajectories.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("x (m)"), "the SVG has axes in metres");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let cld = &v["schemes"]["cld"];
    assert_eq!(cld["reached_goal"], serde_json::json!(true), "{cld}");
    assert_eq!(cld["end_reason"], "goal");
    assert!(cld["data_bits"]["s1"].as_f64().unwrap() > 0.0);
    let md = String::from_utf8_lossy(&o.stdout);
    assert!(md.contains("| cld |") && md.contains("What we measured"), "{md}");
}

#[test]
fn a_sweep_writes_one_point_per_value() {
    let dir = temp_dir("sweep");
    let scenario = short_factory(&dir);
    let out = dir.join("out");
    let o = run(&["sim", "--scenario", &scenario, "--out", out.to_str().unwrap(), "--sweep", "alpha1=0,0.5"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(v["scheme"], "cld");
    assert_eq!(v["field"], "rate");
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    assert_eq!(points[1]["value"], serde_json::json!(0.5));
    for f in ["sweep.md", "sweep.png", "sweep-trajectories.svg", "sweep-trajectories.png"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
}

#[test]
fn bad_arguments_are_refused_clearly() {
    let dir = temp_dir("bad");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["sim", "--out", out, "--sweep", "alpha9=1"], "alpha9"),
        (vec!["sim", "--out", out, "--sweep", "alpha2=1,x"], "\"x\""),
        (vec!["sim", "--out", out, "--sweep", "alpha2"], "NAME=V1"),
        (vec!["sim", "--out", out, "--sweep", "rate=-1"], "rate"),
        (vec!["sim", "--out", out, "--scheme", "teleport"], "teleport"),
        (vec!["sim", "--out", out, "--scenario", "/nonexistent/scene.toml"], "/nonexistent/scene.toml"),
    ] {
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} must fail");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// `sim --trace` records one solve per step of the run, and the trace replays exactly.
#[test]
fn a_simulated_run_is_traced_and_replays_exactly() {
    let dir = temp_dir("trace");
    let scenario = short_factory(&dir);
    let out = dir.join("out");
    let trace = dir.join("run.mcap");
    let o = run(&[
        "sim",
        "--scenario",
        &scenario,
        "--scheme",
        "rda",
        "--out",
        out.to_str().unwrap(),
        "--trace",
        trace.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let steps = v["schemes"]["rda"]["steps"].as_u64().unwrap();
    let s = run(&["trace", "summary", "--json", trace.to_str().unwrap()]);
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&s.stdout).unwrap();
    assert_eq!(summary["solves"].as_u64().unwrap(), steps, "one record per simulated step");
    assert_eq!(summary["dropped"].as_u64(), Some(0));
    let r = run(&["trace", "replay", "--json", trace.to_str().unwrap()]);
    let replay: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(replay["replayed"].as_u64().unwrap(), steps);
    assert!(replay["max_abs_diff"].as_f64().unwrap() <= 1e-9, "{}", replay["max_abs_diff"]);
    let e = run(&["trace", "export", trace.to_str().unwrap(), "--out", dir.join("csv").to_str().unwrap()]);
    assert!(e.status.success());
    let solves = std::fs::read_to_string(dir.join("csv").join("solves.csv")).unwrap();
    assert_eq!(solves.lines().count() as u64, steps + 1, "a header and one row per record");
}

/// `sim --scenario factory-traffic` runs with and without `--no-prediction`; its summary has
/// the fields of a world that moves (contacts with their obstacle, clearance to static and
/// moving obstacles apart, the waiting time), and its trace replays exactly.
#[test]
fn a_traffic_run_reports_its_movers_and_replays_exactly() {
    let dir = temp_dir("traffic");
    let out = dir.join("out");
    let trace = dir.join("run.mcap");
    let o = run(&[
        "sim",
        "--scenario",
        "factory-traffic",
        "--scheme",
        "cld",
        "--no-prediction",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        serde_json::from_slice::<serde_json::Value>(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
            ["schemes"]["cld"]["prediction"],
        serde_json::json!(false)
    );
    let o = run(&[
        "sim",
        "--scenario",
        "factory-traffic",
        "--scheme",
        "cld",
        "--out",
        out.to_str().unwrap(),
        "--trace",
        trace.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = run(&["trace", "replay", "--json", trace.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let replay: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert!(replay["replayed"].as_u64().unwrap() > 10, "{replay}");
    assert!(replay["max_abs_diff"].as_f64().unwrap() <= 1e-9, "{}", replay["max_abs_diff"]);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let cld = &v["schemes"]["cld"];
    assert_eq!(cld["prediction"], serde_json::json!(true));
    for field in ["min_clearance_static_m", "min_clearance_moving_m", "waiting_time_s"] {
        assert!(cld[field].is_number(), "{field}: {cld}");
    }
    assert!(cld["min_clearance_static_m"].as_f64().unwrap() > 0.0, "{cld}");
    let mover = cld["closest_mover"]["obstacle"].as_str().unwrap();
    assert!(["forklift", "person", "cart"].contains(&mover), "{cld}");
    for e in cld["collision_events"].as_array().unwrap() {
        assert_eq!(e["moving"], serde_json::json!(true), "{e}");
    }
    assert_eq!(cld["collision_events"].as_array().unwrap().len() as u64, cld["collisions"].as_u64().unwrap());
}
