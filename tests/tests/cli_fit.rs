//! The fitting commands as a separate process: generate samples from a known truth, fit them,
//! write and reload the fitted scenario; learning curves; the regions picture; and bad input
//! files that must fail with the line named.

use std::path::PathBuf;
use std::process::Output;

use cldnav::model::channel::Sensor;
use cldnav::scenario::Scenario;
use cldnav_tests::FACTORY_TOML as FACTORY;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("cldnav-fit-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn file(name: &str, text: &str) -> String {
    let p = dir().join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn path(name: &str) -> String {
    dir().join(name).to_str().unwrap().to_string()
}

fn cldnav(args: &[&str]) -> Output {
    cldnav_tests::run(args)
}

fn ok(args: &[&str]) -> String {
    let out = cldnav(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).to_string()
}

fn fails(args: &[&str]) -> String {
    let out = cldnav(args);
    assert!(!out.status.success(), "{args:?} must fail; printed {}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn db(s: &Sensor) -> (f64, f64) {
    (10.0 * s.default_loss.beta.log10(), s.default_loss.alpha)
}

/// Truth: s1 at (-27 dB, 2.0), the machine's shadow of s2 at (-43 dB, 3.6). Fitted from 3000
/// samples with 1 dB shadowing, reloaded from the written copy: within 0.2 in alpha and 1.5 dB
/// in beta (about 4 standard errors for the smallest group, the machine shadow's ~180 samples).
#[test]
fn generate_fit_and_reload_a_channel() {
    let truth =
        FACTORY.replacen("loss = { beta_db = -30.0, alpha = 2.2 }", "loss = { beta_db = -27.0, alpha = 2.0 }", 1);
    let truth = truth.replace("loss = { beta_db = -38.0, alpha = 3.2 }", "loss = { beta_db = -43.0, alpha = 3.6 }");
    let truth = file("truth.toml", &truth);
    let samples = path("samples.csv");
    let fitted = path("fitted.toml");
    let printed = ok(&[
        "fit",
        "gen-samples",
        "--scenario",
        "factory",
        "--truth",
        &truth,
        "--noise-db",
        "1",
        "--n",
        "3000",
        "--out",
        &samples,
        "--seed",
        "4",
    ]);
    assert!(printed.contains("wrote 3000 samples"), "{printed}");
    assert_eq!(std::fs::read_to_string(&samples).unwrap().lines().count(), 3001);
    let report = ok(&["fit", "channel", "--scenario", "factory", "--samples", &samples, "--out", &fitted]);
    assert!(report.contains("machine-shadow") && report.contains("nlos (8 derived shadows)"), "{report}");
    assert!(report.contains("wrote"), "{report}");
    let text = std::fs::read_to_string(&fitted).unwrap();
    assert!(text.contains("# The machine's shadow as seen from s2"), "comments survive");
    let sc = Scenario::load(&fitted).unwrap();
    let (s1, s2) = (&sc.mission.sensors[0], &sc.mission.sensors[1]);
    let close = |(b, a): (f64, f64), (tb, ta): (f64, f64), what: &str| {
        assert!((b - tb).abs() < 1.5 && (a - ta).abs() < 0.2, "{what}: fitted ({b}, {a}), truth ({tb}, {ta})");
    };
    close(db(s1), (-27.0, 2.0), "s1 default");
    assert_eq!(s1.regions.len(), 8, "derived shadows written for s1");
    let nlos = s1.regions[0].loss;
    close((10.0 * nlos.beta.log10(), nlos.alpha), (-27.0, 2.0), "s1 shadows (LoS in the truth)");
    close(db(s2), (-30.0, 2.2), "s2 default");
    let m = s2.regions[0].loss;
    close((10.0 * m.beta.log10(), m.alpha), (-43.0, 3.6), "s2 machine shadow");
}

#[test]
fn malformed_sample_files_name_the_line() {
    let cases = [
        ("empty", "", "line 0: the file is empty"),
        ("missing", "x,y,sensor\n1,2,s1\n", "line 1: missing column \"rx_dbm\""),
        ("text", "x,y,sensor,rx_dbm\n1,2,s1,-50\n1,2,s2,loud\n", "line 3: column \"rx_dbm\": \"loud\" is not a number"),
        ("unknown", "x,y,sensor,rx_dbm\n# a comment\n1,2,s7,-50\n", "line 3: unknown sensor \"s7\""),
    ];
    for (name, text, message) in cases {
        let f = file(&format!("{name}.csv"), text);
        let err = fails(&["fit", "channel", "--scenario", "factory", "--samples", &f]);
        assert!(err.contains(message), "{name}: {err}");
    }
    let err = fails(&[
        "fit",
        "learning",
        "--results",
        &file("bad-results.csv", "model,samples,error\ncnn,100,0.4\ncnn,-5,0.3\n"),
    ]);
    assert!(err.contains("line 3: column \"samples\" must be positive"), "{err}");
}

/// Points on the paper's curves with 3 % multiplicative noise (a fixed pattern), fitted and
/// written into the factory's models.
#[test]
fn fit_learning_curves_into_a_scenario() {
    let mut csv = String::from("model,samples,error\n");
    for (name, a, b) in [("cnn", 1.718, 0.3781), ("svm", 4.55, 0.7268)] {
        for i in 0..20 {
            let n = 100.0 * 100f64.powf(i as f64 / 19.0);
            let wobble = 1.0 + 0.03 * ((i * 7 % 5) as f64 - 2.0) / 2.0;
            csv.push_str(&format!("{name},{n:.1},{:.6}\n", a * n.powf(-b) * wobble));
        }
    }
    let results = file("results.csv", &csv);
    let out = path("learned.toml");
    let report = ok(&["fit", "learning", "--results", &results, "--scenario", "factory", "--out", &out]);
    assert!(report.contains("cnn") && report.contains("svm") && report.contains("wrote"), "{report}");
    let sc = Scenario::load(&out).unwrap();
    for (m, (a, b)) in sc.mission.models.iter().zip([(1.718, 0.3781), (4.55, 0.7268)]) {
        assert!((m.a / a - 1.0).abs() < 0.1 && (m.b - b).abs() < 0.02, "{}: ({}, {})", m.name, m.a, m.b);
    }
    let other = file("other.csv", "model,samples,error\nrnn,100,0.5\nrnn,1000,0.2\nrnn,5000,0.1\n");
    let err = fails(&["fit", "learning", "--results", &other, "--scenario", "factory", "--out", &path("x.toml")]);
    assert!(err.contains("model \"rnn\" is not in the scenario"), "{err}");
    fails(&["fit", "learning", "--results", &other, "--out", &path("x.toml")]);
}

#[test]
fn regions_picture_and_generator_checks() {
    let svg = path("regions.svg");
    let printed = ok(&["fit", "regions", "--scenario", "factory", "--out", &svg]);
    assert!(
        printed.contains("sensor s1: 8 regions derived") && printed.contains("sensor s2: 1 regions from the scenario"),
        "{printed}"
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
    assert_eq!(text.matches("<title>shadow-").count(), 8);
    assert_eq!(text.matches("<title>machine-shadow</title>").count(), 1);
    let moved = file("moved.toml", &FACTORY.replace("position = [7.0, 8.6]", "position = [7.0, 9.0]"));
    let err = fails(&[
        "fit",
        "gen-samples",
        "--scenario",
        "factory",
        "--truth",
        &moved,
        "--noise-db",
        "1",
        "--n",
        "10",
        "--out",
        &path("m.csv"),
    ]);
    assert!(err.contains("truth sensor \"s1\" is not in the scenario"), "{err}");
    let err =
        fails(&["fit", "gen-samples", "--scenario", "factory", "--noise-db=-1", "--n", "10", "--out", &path("m.csv")]);
    assert!(err.contains("noise must be"), "{err}");
}
