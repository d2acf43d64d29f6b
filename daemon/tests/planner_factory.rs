//! The planner on the built-in `factory` scenario: MM descent, verification, schemes, and the
//! statuses of plans that cannot be made safe.

use cldnav::model::geometry::{ConvexPolygon2, Vec2};
use cldnav::model::learning::DataLedger;
use cldnav::planner::scheme::Scheme;
use cldnav::planner::verify::verify;
use cldnav::planner::{PlanOutcome, PlanStatus, Planner, RobotState, Snapshot, WarmStart};
use cldnav::scenario::Scenario;

fn factory() -> Scenario {
    Scenario::load("factory").expect("the built-in scenario is valid")
}

fn plan_from(sc: &Scenario, state: RobotState, obstacles: &[ConvexPolygon2]) -> PlanOutcome {
    let ledger = DataLedger::new(sc.mission.sensors.len(), sc.mission.models.len());
    let snap = Snapshot { state, obstacles, mission: &sc.mission, ledger: &ledger };
    Planner::new().plan(&snap, &mut WarmStart::default())
}

fn start(sc: &Scenario) -> RobotState {
    RobotState { pose: sc.start, control: [0.0, 0.0], time_s: 0.0 }
}

#[test]
fn cld_merit_never_increases_and_the_plan_verifies() {
    let sc = factory();
    let out = plan_from(&sc, start(&sc), &sc.obstacles);
    assert!(matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded), "{:?}", out.status);
    let d = &out.diagnostics;
    assert!(!d.iterations.is_empty());
    let seed = d.seeds.iter().find(|(n, _)| *n == d.seed).expect("the chosen seed is listed").1;
    let mut previous = seed;
    for (i, it) in d.iterations.iter().enumerate() {
        assert!(it.merit <= previous + 1e-9 * previous.abs().max(1.0), "iteration {i}: {} after {previous}", it.merit);
        previous = it.merit;
    }
    assert!(d.iterations.iter().any(|it| it.accepted), "at least one MM step improves on the seed");
    assert!(previous < seed, "MM improved the seed: {previous} vs {seed}");
    let h = sc.mission.settings.horizon;
    assert_eq!(out.plan.states.len(), h + 1);
    assert_eq!(out.plan.controls.len(), h);
    assert_eq!(out.plan.clearance.len(), h);
    for (step, c) in out.plan.clearance.iter().enumerate() {
        assert!(*c >= sc.mission.settings.d_min, "step {}: clearance {c}", step + 1);
    }
    // The published clearance is the exact one, recomputed independently here.
    let v = verify(&sc.mission.robot, &out.plan.states, &sc.obstacles, sc.mission.settings.d_min);
    assert!(v.passed());
    assert_eq!(v.clearance, out.plan.clearance);
    assert_eq!(out.plan.rates.len(), 2);
    assert!(out.plan.rates.iter().flatten().all(|r| r.is_finite() && *r > 0.0));
}

#[test]
fn every_scheme_plans_a_verified_first_step() {
    for scheme in Scheme::ALL {
        let mut sc = factory();
        sc.mission.scheme = scheme;
        let out = plan_from(&sc, start(&sc), &sc.obstacles);
        assert!(matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded), "{scheme}: {:?}", out.status);
        assert!(out.plan.clearance.iter().all(|c| *c >= sc.mission.settings.d_min), "{scheme}");
        let moved = out.plan.states.last().unwrap()[0] - sc.start[0];
        assert!(moved > 1.0, "{scheme} drives towards the goal: {moved} m");
        let c = &out.diagnostics.objective;
        assert_eq!(c.c1 != 0.0, scheme.uses_rate(), "{scheme}: C1 present exactly when the scheme uses it");
        assert_eq!(c.c2 != 0.0, scheme.uses_learning(), "{scheme}: C2");
        assert_eq!(c.c3 != 0.0, scheme.uses_safety_reward(), "{scheme}: C3");
    }
}

/// A plan forced straight through the crate is caught by verification.
#[test]
fn a_planted_collision_is_caught() {
    let sc = factory();
    let controls = vec![[1.0, 0.0]; 20];
    let states = sc.mission.robot.kinematics.rollout([2.0, 5.2, 0.0], &controls, 0.2);
    let v = verify(&sc.mission.robot, &states, &sc.obstacles, sc.mission.settings.d_min);
    assert!(!v.passed());
    assert!(v.min_clearance() < 0.0, "penetration shows as negative clearance: {}", v.min_clearance());
    let first = v.failing_steps[0];
    assert!((4..=8).contains(&first), "the crate is reached after about 1 m: step {first}");
}

/// At full speed 0.3 m in front of a wall no plan can keep d_min (braking needs 0.5 m): the
/// planner must not call its plan safe, and what it publishes brakes.
#[test]
fn an_unavoidable_wall_gives_a_braking_plan() {
    let sc = factory();
    let wall = ConvexPolygon2::rectangle(Vec2::new(2.0 + 0.3 + 0.3 + 0.25, 5.0), Vec2::new(0.5, 6.0), 0.0).unwrap();
    let state = RobotState { pose: [2.0, 5.0, 0.0], control: [1.0, 0.0], time_s: 0.0 };
    let out = plan_from(&sc, state, &[wall]);
    assert!(matches!(out.status, PlanStatus::Unsafe | PlanStatus::Infeasible), "{:?}", out.status);
    let v: Vec<f64> = out.plan.controls.iter().map(|u| u[0]).collect();
    assert!(v.windows(2).all(|w| w[1] <= w[0]), "braking plan slows down monotonically: {v:?}");
    assert!(v[4] == 0.0, "stopped within a second: {v:?}");
}

#[test]
fn a_nan_state_is_bad_input() {
    let sc = factory();
    let state = RobotState { pose: [f64::NAN, 5.0, 0.0], control: [0.0, 0.0], time_s: 0.0 };
    let out = plan_from(&sc, state, &sc.obstacles);
    assert!(matches!(out.status, PlanStatus::BadInput(ref r) if r.contains("NaN")), "{:?}", out.status);
}

/// A measured control outside the box (odometry noise) is planned from the nearest control in
/// the box instead of making the rate limit on the first step unsatisfiable.
#[test]
fn a_measured_control_outside_the_box_still_plans() {
    let sc = factory();
    for control in [[-0.25, 0.0], [1.25, 0.0], [0.0, 2.2]] {
        let state = RobotState { pose: sc.start, control, time_s: 0.0 };
        let out = plan_from(&sc, state, &sc.obstacles);
        assert!(matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded), "{control:?}: {:?}", out.status);
    }
}
