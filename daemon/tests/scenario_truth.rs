//! The scenario's `[truth]` channel: by default the simulated world is the planner's model; an
//! override changes what the simulator credits and nothing the planner sees; bad overrides are
//! refused with the field named.

use cldnav::planner::scheme::Scheme;
use cldnav::scenario::{Scenario, ScenarioError, BUILT_IN};
use cldnav::sim::closed_loop::{run, RunLimits};

fn factory_text() -> &'static str {
    BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("factory is built in").1
}

fn with_truth(truth: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml(&format!("{}\n{truth}\n", factory_text()))
}

fn error_of(truth: &str) -> String {
    match with_truth(truth) {
        Ok(_) => panic!("must be refused: {truth}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn by_default_the_truth_is_the_model() {
    for (name, _) in BUILT_IN {
        let sc = Scenario::load(name).unwrap();
        assert_eq!(sc.truth_sensors.len(), sc.mission.sensors.len());
        for (m, t) in sc.mission.sensors.iter().zip(&sc.truth_sensors) {
            assert_eq!(m.default_loss, t.default_loss, "{name}/{}", m.name);
            assert_eq!(m.regions.len(), t.regions.len(), "{name}/{}", m.name);
        }
    }
}

#[test]
fn an_override_changes_the_credited_data_only() {
    let truth = with_truth("[[truth.sensors]]\nname = \"s2\"\nloss = { beta_db = -36.0, alpha = 2.2 }\nregions = []\n")
        .expect("valid override");
    assert!(truth.truth_sensors[1].regions.is_empty());
    assert_eq!(truth.mission.sensors[1].regions.len(), 1, "the planner keeps its model");
    assert_ne!(truth.truth_sensors[1].default_loss, truth.mission.sensors[1].default_loss);
    let mut model = Scenario::load("factory").unwrap();
    // RDA's objective does not read the ledger, so both runs drive the same path.
    model.mission.scheme = Scheme::Rda;
    let mut truth = truth;
    truth.mission.scheme = Scheme::Rda;
    let limits = RunLimits { max_steps: 15, ..RunLimits::default() };
    let a = run(&model, &limits, |_, _, _| {});
    let b = run(&truth, &limits, |_, _, _| {});
    assert_eq!(a.steps.len(), 15);
    assert_eq!(a.final_state, b.final_state, "the planner saw the same world");
    assert_eq!(a.ledger.bits_per_sensor[0], b.ledger.bits_per_sensor[0], "s1 is not overridden");
    let (s2_model, s2_truth) = (a.ledger.bits_per_sensor[1], b.ledger.bits_per_sensor[1]);
    println!("s2 over 15 steps: {s2_model:.4e} bits with the model, {s2_truth:.4e} with the 6 dB weaker truth");
    assert!(s2_truth < s2_model, "a weaker true channel delivers less: {s2_truth} vs {s2_model}");
}

#[test]
fn bad_overrides_name_the_field() {
    let e = error_of("[[truth.sensors]]\nname = \"s9\"\nloss = { beta_db = -36.0, alpha = 2.2 }\n");
    assert!(e.contains("truth.sensors[0].name") && e.contains("s9"), "{e}");
    let e = error_of("[[truth.sensors]]\nname = \"s1\"\n");
    assert!(e.contains("truth.sensors[0]") && e.contains("neither"), "{e}");
    let e = error_of(
        "[[truth.sensors]]\nname = \"s1\"\nloss = { beta_db = -36.0, alpha = 2.2 }\n\
         [[truth.sensors]]\nname = \"s1\"\nregions = []\n",
    );
    assert!(e.contains("truth.sensors[1].name") && e.contains("twice"), "{e}");
    let e = error_of("[[truth.sensors]]\nname = \"s1\"\nloss = { beta_db = -36.0, alpha = 0.5 }\n");
    assert!(e.contains("truth.sensors[0].loss.alpha"), "{e}");
    let e = error_of("[[truth.sensors]]\nname = \"s1\"\nregions = [{ vertices = [[0.0, 0.0], [1.0, 0.0]], loss = { beta_db = -40.0, alpha = 3.0 } }]\n");
    assert!(e.contains("truth.sensors[0].regions[0].vertices"), "{e}");
    let e = error_of("[truth]\nsensor = []\n");
    assert!(e.contains("sensor"), "{e}");
}
