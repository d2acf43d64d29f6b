//! The planner on the built-in `factory` scenario: MM descent, verification, schemes, and the
//! statuses of plans that cannot be made safe.

use cldnav::model::geometry::{ConvexPolygon2, Vec2};
use cldnav::model::motion::ObstacleTrack;
use cldnav::planner::scheme::Scheme;
use cldnav::planner::verify::verify;
use cldnav::planner::{PlanOutcome, PlanStatus, Planner, RobotState, SeedKind, Snapshot, WarmStart};
use cldnav::scenario::Scenario;

fn factory() -> Scenario {
    let mut sc = Scenario::load("factory").expect("the built-in scenario is valid");
    // These tests are about the plans, not the machine: with the wall-clock deadline a loaded
    // machine (the test command runs tests in parallel) can cut a replan short and change them.
    sc.mission.settings.deadline = cldnav::planner::settings::Deadline::Off;
    sc
}

fn plan_from(sc: &Scenario, state: RobotState, obstacles: &[ConvexPolygon2]) -> PlanOutcome {
    let ledger = sc.mission.empty_ledger();
    let snap = Snapshot::new(state, obstacles, &sc.mission, &ledger);
    Planner::new().plan(&snap, &mut WarmStart::default())
}

fn start(sc: &Scenario) -> RobotState {
    sc.start_state()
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
    let v = verify(
        &sc.mission.robot,
        &out.plan.states,
        &out.plan.controls,
        0.2,
        &ObstacleTrack::all_fixed(&sc.obstacles),
        sc.mission.settings.d_min,
    );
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
    let v = verify(
        &sc.mission.robot,
        &states,
        &controls,
        0.2,
        &ObstacleTrack::all_fixed(&sc.obstacles),
        sc.mission.settings.d_min,
    );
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

/// The footprint's front edge at `pose` continued by a `length` x 0.4 m box `gap` metres ahead
/// (the factory robot is 0.6 m x 0.4 m about its centre).
fn box_ahead(pose: [f64; 3], gap: f64, length: f64) -> ConvexPolygon2 {
    let (s, c) = pose[2].sin_cos();
    let at = |x: f64, y: f64| Vec2::new(pose[0] + c * x - s * y, pose[1] + s * x + c * y);
    let x0 = 0.3 + gap;
    ConvexPolygon2::new(&[at(x0, -0.2), at(x0 + length, -0.2), at(x0 + length, 0.2), at(x0, 0.2)]).unwrap()
}

/// Issue 13, finding 1: an obstacle whose edge is flush with the robot's front edge made parry's
/// contact query return `None` (GJK: intersecting, then EPA failed) and the planner panic, on
/// about one heading in nine. Touching is contact: `InCollision`, never `Ok`.
#[test]
fn an_obstacle_flush_with_the_footprint_is_contact_not_a_panic() {
    let sc = factory();
    let ledger = sc.mission.empty_ledger();
    let mut planner = Planner::new();
    for k in 0..64 {
        for gap in [0.0, 1e-12] {
            let pose = [6.62274, 8.27040, k as f64 * 0.1];
            let mut obstacles = sc.obstacles.clone();
            obstacles.push(box_ahead(pose, gap, 1.0));
            let state = RobotState { pose, control: [0.0, 0.0], time_s: 0.0 };
            let snap = Snapshot::new(state, &obstacles, &sc.mission, &ledger);
            let out = planner.plan(&snap, &mut WarmStart::default());
            assert_eq!(out.status, PlanStatus::InCollision, "heading {}, gap {gap}", pose[2]);
            assert!(out.plan.clearance.iter().all(|c| c.is_finite()), "{:?}", out.plan.clearance);
        }
    }
}

/// The issue's own example (coordinates rounded to 5 decimals: the box overlaps the front edge
/// by 5e-7 m), after the factory obstacles and one warm-up state.
#[test]
fn the_issue_example_is_in_collision() {
    let sc = factory();
    let touching = ConvexPolygon2::new(&[
        Vec2::new(6.40942, 8.56108),
        Vec2::new(5.46996, 8.90372),
        Vec2::new(5.33290, 8.52793),
        Vec2::new(6.27237, 8.18529),
    ])
    .unwrap();
    let mut obstacles = sc.obstacles.clone();
    obstacles.push(touching);
    let ledger = sc.mission.empty_ledger();
    let mut planner = Planner::new();
    let mut warm = WarmStart::default();
    let warm_up = Snapshot::new(start(&sc), &sc.obstacles, &sc.mission, &ledger);
    planner.plan(&warm_up, &mut warm);
    let state = RobotState { pose: [6.62274, 8.27040, 2.79187], control: [0.0, 0.0], time_s: 0.2 };
    let snap = Snapshot::new(state, &obstacles, &sc.mission, &ledger);
    let out = planner.plan(&snap, &mut warm);
    assert_eq!(out.status, PlanStatus::InCollision);
}

/// Issue 13, finding 2: under PMM+Commu a triangle of circumradius 0.4 mm (valid input) made a
/// disc 16-gon the convexity check refuses, and the planner panicked.
#[test]
fn a_tiny_obstacle_under_pmm_plans() {
    let mut sc = factory();
    sc.mission.scheme = Scheme::PmmCommu;
    let c = Vec2::new(2.5, 5.0);
    let r = 4e-4;
    let tiny = ConvexPolygon2::new(&[0.0f64, 2.1, 4.2].map(|a| c + Vec2::new(a.cos(), a.sin()) * r)).unwrap();
    let mut obstacles = sc.obstacles.clone();
    obstacles.push(tiny);
    let out = plan_from(&sc, start(&sc), &obstacles);
    assert!(!matches!(out.status, PlanStatus::BadInput(_) | PlanStatus::InCollision), "{:?}", out.status);
    if matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded) {
        assert!(out.plan.clearance.iter().all(|c| *c >= sc.mission.settings.d_min), "{:?}", out.plan.clearance);
    }
}

/// Issue 13, finding 8: a robot overlapping an obstacle gets `InCollision` and a recovery plan
/// that never goes deeper: an obstacle over its rear is left forward, one over its front (the
/// factory robot cannot reverse) is braked at, and with reverse allowed it backs out.
#[test]
fn a_robot_in_collision_gets_a_recovery_plan() {
    let sc = factory();
    let pose: [f64; 3] = [5.0, 8.0, 0.4];
    let (s, c) = pose[2].sin_cos();
    let behind = |depth: f64| {
        let at = |x: f64, y: f64| Vec2::new(pose[0] + c * x - s * y, pose[1] + s * x + c * y);
        let x1 = -0.3 + depth;
        ConvexPolygon2::new(&[at(x1 - 1.0, -0.3), at(x1, -0.3), at(x1, 0.3), at(x1 - 1.0, 0.3)]).unwrap()
    };
    let cases = [
        (behind(0.05), [0.0, 1.0], SeedKind::RecoveryForward),
        (box_ahead(pose, -0.05, 1.0), [0.0, 1.0], SeedKind::RecoveryBrake),
        (box_ahead(pose, -0.05, 1.0), [-0.5, 1.0], SeedKind::RecoveryReverse),
    ];
    for (obstacle, speed, expected) in cases {
        let mut sc = sc.clone();
        sc.mission.robot.limits.min[0] = speed[0];
        sc.mission.robot.limits.max[0] = speed[1];
        let obstacles = [obstacle];
        let state = RobotState { pose, control: [0.0, 0.0], time_s: 0.0 };
        let out = plan_from(&sc, state, &obstacles);
        assert_eq!(out.status, PlanStatus::InCollision, "{expected:?}");
        assert_eq!(out.diagnostics.seed, expected);
        let now =
            verify(&sc.mission.robot, &[pose, pose], &[[0.0, 0.0]], 0.2, &ObstacleTrack::all_fixed(&obstacles), 0.0)
                .clearance[0];
        assert!((now + 0.05).abs() < 1e-9, "{now}");
        let clearance = &out.plan.clearance;
        assert!(clearance.iter().all(|c| *c >= now - 1e-9), "{expected:?}: never deeper: {clearance:?}");
        if expected != SeedKind::RecoveryBrake {
            assert!(
                clearance.last().unwrap() >= &sc.mission.settings.d_min,
                "{expected:?}: out and clear: {clearance:?}"
            );
        }
        assert!(out.plan.controls.last().unwrap()[0] == 0.0, "{expected:?}: ends stopped: {:?}", out.plan.controls);
    }
}

/// Issue 13, finding 9: every value the validation accepts is one the planner can use. From the
/// factory start, with every weight at `MAX_WEIGHT`, with each single weight there (the others
/// at their defaults), and with every sensor at either end of `POWER_RANGE_W`, the plan is
/// verified (`Ok` or `Degraded`), never `Infeasible` or `Unsafe`.
#[test]
fn every_accepted_weight_and_power_plans_a_verified_plan() {
    use cldnav::model::channel::POWER_RANGE_W;
    use cldnav::planner::settings::{Weights, MAX_WEIGHT};
    let base = factory();
    let mut cases: Vec<(String, Scenario)> = Vec::new();
    let mut all = base.clone();
    for name in Weights::NAMES {
        all.mission.weights.set(name, MAX_WEIGHT).unwrap();
        let mut one = base.clone();
        one.mission.weights.set(name, MAX_WEIGHT).unwrap();
        cases.push((format!("{name} at MAX_WEIGHT"), one));
    }
    cases.push(("every weight at MAX_WEIGHT".into(), all));
    for power in [POWER_RANGE_W.0, POWER_RANGE_W.1] {
        let mut sc = base.clone();
        sc.mission.sensors.iter_mut().for_each(|s| s.power_w = power);
        cases.push((format!("every sensor at {power} W"), sc));
    }
    let mut failures = Vec::new();
    for (what, sc) in &cases {
        for scheme in Scheme::ALL {
            let mut sc = sc.clone();
            sc.mission.scheme = scheme;
            let out = plan_from(&sc, start(&sc), &sc.obstacles);
            let verified = out.plan.clearance.iter().all(|c| *c >= sc.mission.settings.d_min);
            if !matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded) || !verified {
                failures.push(format!("{what}, {scheme}: {:?}", out.status));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
