//! What the learning term C2 does to a plan, on a scene where only C2 pulls sideways: an open
//! floor, a straight reference along y = 0, and two sensors placed symmetrically ahead of the
//! robot, one per model, with the rate term off (alpha1 = 0). Whatever lateral move the plan
//! makes is C2's doing, and its side must be the sensor whose model gains more per bit
//! (`a b n^(-b-1)`); swapping the two models' curves must swap the side (docs/learning.md).

use cldnav::planner::{PlanStatus, Planner, RobotState, Snapshot, WarmStart};
use cldnav::scenario::Scenario;

/// `cnn` feeds the sensor at +y, `svm` the one at -y; `(a, b)` of each model as given, both with
/// `historical` samples of `bits_per_sample` bits.
fn scene(cnn: (f64, f64), svm: (f64, f64), historical: f64, bits_per_sample: f64, alpha2: f64) -> Scenario {
    let text = format!(
        r#"
name = "c2-mechanism"
[robot]
kinematics = "unicycle"
footprint = [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]]
speed = [0.0, 1.0]
turn = [-1.5, 1.5]
acceleration = 1.0
turn_rate = 3.0
nominal_speed = 0.8
[planner]
horizon = 20
step_s = 0.2
[mission]
start = [0.0, 0.0, 0.0]
goal = [30.0, 0.0]
scheme = "cld"
[weights]
rate = 0.0
learning = {alpha2}
[[models]]
name = "cnn"
a = {}
b = {}
historical_samples = {historical}
bits_per_sample = {bits_per_sample}
[[models]]
name = "svm"
a = {}
b = {}
historical_samples = {historical}
bits_per_sample = {bits_per_sample}
[[sensors]]
name = "north"
position = [4.0, 2.5]
power_w = 0.02
model = "cnn"
loss = {{ beta_db = -30.0, alpha = 2.2 }}
[[sensors]]
name = "south"
position = [4.0, -2.5]
power_w = 0.02
model = "svm"
loss = {{ beta_db = -30.0, alpha = 2.2 }}
"#,
        cnn.0, cnn.1, svm.0, svm.1
    );
    Scenario::from_toml(&text).expect("the mechanism scene is valid")
}

/// The plan's largest lateral offset towards +y (negative: towards -y) over a few closed-loop
/// replans, each from the previous plan's first step.
fn lateral_pull(sc: &Scenario) -> f64 {
    let mut planner = Planner::new();
    let mut warm = WarmStart::default();
    let ledger = sc.mission.empty_ledger();
    let mut state = sc.start_state();
    let mut extreme: f64 = 0.0;
    for step in 0..6 {
        let snap = Snapshot::new(state, &sc.obstacles, &sc.mission, &ledger);
        let out = planner.plan(&snap, &mut warm);
        assert!(matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded), "step {step}: {:?}", out.status);
        for s in &out.plan.states {
            if s[1].abs() > extreme.abs() {
                extreme = s[1];
            }
        }
        state = RobotState {
            pose: out.plan.states[1],
            control: out.plan.controls[0],
            time_s: state.time_s + sc.mission.settings.step_s,
        };
    }
    extreme
}

const CNN: (f64, f64) = (1.718, 0.3781);
const SVM: (f64, f64) = (4.55, 0.7268);

/// Per-bit value `a b n^(-b-1)` of a curve at `n` samples (bits per sample equal here).
fn per_bit((a, b): (f64, f64), n: f64) -> f64 {
    a * b * n.powf(-b - 1.0)
}

#[test]
fn with_alpha1_zero_the_plan_bends_towards_the_model_that_gains_more_per_bit() {
    // At 1000 historical samples the CNN's flatter curve gains 2.2x more per bit than the SVM's.
    assert!(per_bit(CNN, 1000.0) > 2.0 * per_bit(SVM, 1000.0));
    let north = lateral_pull(&scene(CNN, SVM, 1000.0, 2e4, 20.0));
    assert!(north > 0.05, "the plan should bend north, towards the CNN's sensor: {north:.3} m");
    // Swapping the curves swaps the preference.
    let south = lateral_pull(&scene(SVM, CNN, 1000.0, 2e4, 20.0));
    assert!(south < -0.05, "with the curves swapped it should bend south: {south:.3} m");
    // And without the learning term nothing pulls sideways.
    let none = lateral_pull(&scene(CNN, SVM, 1000.0, 2e4, 0.0));
    assert!(none.abs() < 0.02, "no learning term, no lateral pull: {none:.3} m");
}

#[test]
fn below_the_flip_the_steeper_curve_wins() {
    // The curves' per-bit values cross at about 106 samples. C2 values the error after the
    // horizon, so what counts is the samples the horizon is predicted to bring too: at 2e4 bits
    // per sample a horizon near a sensor brings a few hundred, past the crossing even from 10
    // historical samples (the CNN still wins there). At 2e5 bits per sample it brings a few
    // tens: from 10 samples the SVM's steeper curve gains more per bit, and the plan bends
    // towards its sensor.
    assert!(per_bit(SVM, 40.0) > 1.3 * per_bit(CNN, 40.0));
    let pull = lateral_pull(&scene(CNN, SVM, 10.0, 2e5, 20.0));
    assert!(pull < -0.05, "the plan should bend south, towards the SVM's sensor: {pull:.3} m");
    let fed = lateral_pull(&scene(CNN, SVM, 10.0, 2e4, 20.0));
    assert!(fed > 0.0, "with the horizon's data past the crossing the CNN wins again: {fed:.3} m");
}
