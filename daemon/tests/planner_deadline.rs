//! The replan deadline (issue 14): a replan that cannot finish MM in time returns what it has,
//! verified, as `Degraded` (cut short by the deadline), or the braking plan when nothing it has
//! verifies; a generous deadline changes nothing.

use cldnav::model::geometry::{ConvexPolygon2, Vec2};
use cldnav::model::motion::ObstacleTrack;
use cldnav::planner::settings::Deadline;
use cldnav::planner::verify::verify;
use cldnav::planner::{PlanOutcome, PlanStatus, Planner, Snapshot, WarmStart};
use cldnav::scenario::Scenario;

fn factory() -> Scenario {
    Scenario::load("factory").expect("the built-in scenario is valid")
}

fn plan_cold(sc: &Scenario) -> PlanOutcome {
    let ledger = sc.mission.empty_ledger();
    let snap = Snapshot::new(sc.start_state(), &sc.obstacles, &sc.mission, &ledger);
    Planner::new().plan(&snap, &mut WarmStart::default())
}

/// 64 octagons near the robot, on both sides of its line, 0.45 m apart, with their names.
fn octagon_grid() -> (Vec<ConvexPolygon2>, Vec<String>) {
    let octagons = (0..64)
        .map(|i| {
            let side = if (i / 8) % 2 == 1 { -1.0 } else { 1.0 };
            let c = Vec2::new(2.0 + 0.45 * (i % 8) as f64, 5.0 + side * (0.7 + 0.3 * (i / 16) as f64));
            ConvexPolygon2::regular(c, 0.15, 8).expect("an octagon")
        })
        .collect();
    (octagons, (0..64).map(|i| format!("oct{i}")).collect())
}

/// factory with its obstacles replaced by the 64 octagons, no pair cap, and `deadline_ms`.
fn crowded(deadline_ms: f64) -> Scenario {
    let mut sc = factory();
    (sc.obstacles, sc.obstacle_names) = octagon_grid();
    sc.mission.settings.max_pairs_per_step = 64;
    sc.mission.settings.deadline = Deadline::Millis(deadline_ms);
    sc
}

/// Whether the outcome's plan keeps `d_min` from every obstacle at every step and between the
/// steps (checked here, not taken from the plan's own clearances).
fn verified(sc: &Scenario, out: &PlanOutcome) -> bool {
    let tracks = ObstacleTrack::all_fixed(&sc.obstacles);
    let m = &sc.mission;
    verify(&m.robot, &out.plan.states, &out.plan.controls, m.settings.step_s, &tracks, m.settings.d_min).passed()
}

#[test]
fn a_deadline_too_short_for_mm_returns_a_verified_degraded_plan() {
    let mut sc = factory();
    sc.mission.settings.deadline = Deadline::Millis(0.1);
    let out = plan_cold(&sc);
    assert_eq!(out.status, PlanStatus::Degraded, "{:?}", out.diagnostics);
    let d = &out.diagnostics;
    assert!(d.deadline.cut_short, "the deadline cut MM short");
    assert_eq!(d.deadline.deadline_ms, 0.1);
    assert!(d.iterations.len() <= 1, "no iteration started after the first overran: {}", d.iterations.len());
    assert!(verified(&sc, &out), "the plan returned is verified against the true shapes");
    let rolled = sc.mission.robot.kinematics.rollout(sc.start, &out.plan.controls, sc.mission.settings.step_s);
    assert_eq!(rolled, out.plan.states, "the plan is an exact rollout of its controls");
    assert!(out.plan.controls.iter().any(|u| u[0] > 0.0), "and it moves the robot");
}

/// Two deadlines that do not bind (a minute, half a minute: far beyond any replan, whatever the
/// machine's load) give the same plan: the budget changes nothing until it binds.
#[test]
fn a_generous_deadline_changes_no_plan() {
    let mut sc = factory();
    sc.mission.settings.deadline = Deadline::Millis(30_000.0);
    let free = plan_cold(&sc);
    let mut generous = sc.clone();
    generous.mission.settings.deadline = Deadline::Millis(60_000.0);
    let out = plan_cold(&generous);
    assert!(!out.diagnostics.deadline.cut_short && !out.diagnostics.deadline.overran);
    assert_eq!(out.plan, free.plan);
    assert_eq!(out.status, free.status);
}

/// Four walls around the start: no way out, so the guide seed drives straight into one. MM
/// would stop the robot; a deadline that leaves no time for MM must not publish the seed.
#[test]
fn with_nothing_verified_in_time_the_braking_plan_is_returned() {
    let mut sc = factory();
    let c = Vec2::new(sc.start[0], sc.start[1]);
    let wall = |dx: f64, dy: f64, w: f64, h: f64| {
        ConvexPolygon2::rectangle(c + Vec2::new(dx, dy), Vec2::new(w, h), 0.0).expect("a wall")
    };
    sc.obstacles =
        vec![wall(1.0, 0.0, 0.2, 2.2), wall(-1.0, 0.0, 0.2, 2.2), wall(0.0, 1.0, 1.8, 0.2), wall(0.0, -1.0, 1.8, 0.2)];
    sc.obstacle_names = (0..4).map(|i| format!("wall{i}")).collect();
    sc.mission.settings.deadline = Deadline::Millis(0.1);
    let out = plan_cold(&sc);
    assert!(out.diagnostics.deadline.cut_short);
    assert_eq!(out.status, PlanStatus::Unsafe, "{:?}", out.diagnostics);
    assert!(out.plan.controls.iter().all(|u| u[0] == 0.0), "a robot at rest brakes by standing still");
    assert!(verified(&sc, &out));
}

/// 64 octagons near the robot (on both sides of its line, 0.45 m apart): the program keeps the
/// nearest pairs of each step and says how many it left out; the plan is still checked against
/// every obstacle.
#[test]
fn many_obstacles_near_the_robot_are_capped_per_step_and_counted() {
    let mut sc = factory();
    (sc.obstacles, sc.obstacle_names) = octagon_grid();
    sc.mission.settings.deadline = Deadline::Millis(60_000.0);
    let out = plan_cold(&sc);
    assert!(out.diagnostics.pairs_left_out > 0, "{:?}", out.diagnostics.pairs_left_out);
    let mut uncapped = sc.clone();
    uncapped.mission.settings.max_pairs_per_step = 64;
    let all = plan_cold(&uncapped);
    assert_eq!(all.diagnostics.pairs_left_out, 0);
    let cones = |o: &PlanOutcome| o.diagnostics.iterations.first().map_or(0, |i| i.size.second_order_cones);
    assert!(cones(&out) * 2 < cones(&all), "the cap shrinks the program: {} vs {}", cones(&out), cones(&all));
    assert!(matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded), "{:?}", out.status);
    assert!(verified(&sc, &out));
}

/// 64 copies of one octagon plan exactly as the octagon alone: repeats are planned once.
#[test]
fn repeated_obstacles_are_planned_once() {
    let mut one = factory();
    one.mission.settings.deadline = Deadline::Millis(60_000.0);
    let octagon = ConvexPolygon2::regular(Vec2::new(2.5, 5.6), 0.15, 8).expect("an octagon");
    one.obstacles = vec![octagon.clone()];
    one.obstacle_names = vec!["oct".into()];
    let mut many = one.clone();
    many.obstacles = vec![octagon; 64];
    many.obstacle_names = (0..64).map(|i| format!("oct{i}")).collect();
    let (a, b) = (plan_cold(&one), plan_cold(&many));
    assert_eq!(a.plan, b.plan);
    assert_eq!(a.status, b.status);
    assert_eq!(b.diagnostics.obstacles_in_reach, 1);
}

/// One slow first iteration does not keep every later replan from optimising: a planner that
/// has just seen a slow one (64 octagons, no pair cap) gets a deadline half that iteration,
/// which starves the next replans; the estimate decays at each of them until MM runs again.
/// Before the decay at starved replans, no later replan ran an iteration at all. The deadline
/// is taken from the slow iteration measured here, so the test holds on any machine.
#[test]
fn one_slow_iteration_does_not_starve_the_following_replans() {
    let crowded = crowded(60_000.0);
    let mut planner = Planner::new();
    let ledger = crowded.mission.empty_ledger();
    let snap = Snapshot::new(crowded.start_state(), &crowded.obstacles, &crowded.mission, &ledger);
    let slow = planner.plan(&snap, &mut WarmStart::default());
    let slow_ms = slow.diagnostics.iterations.first().expect("MM ran without a deadline").solve_ms;

    let mut sc = factory();
    sc.mission.settings.deadline = Deadline::Millis(0.5 * slow_ms);
    let ledger = sc.mission.empty_ledger();
    let snap = Snapshot::new(sc.start_state(), &sc.obstacles, &sc.mission, &ledger);
    let runs: Vec<usize> =
        (0..20).map(|_| planner.plan(&snap, &mut WarmStart::default()).diagnostics.iterations.len()).collect();
    assert_eq!(runs[0], 0, "the first replan after the slow one is starved (deadline {:.1} ms)", 0.5 * slow_ms);
    assert!(runs.iter().any(|&n| n > 0), "no replan optimised again: {runs:?}");
}

/// A program whose solve cannot finish in what is left is not handed to Clarabel: its setup and
/// first factorization cannot be interrupted, and on 64 octagons (no pair cap) they alone took
/// 5-7 ms of a 10 ms deadline, so such solves overran it and returned nothing usable (each one
/// recorded as a `MaxTime` iteration before the prediction existed). A planner that has seen no
/// solve yet predicts from the prior cost, whose setup alone does not fit here.
#[test]
fn a_solve_that_cannot_finish_in_time_is_not_started() {
    let sc = crowded(10.0);
    let out = plan_cold(&sc);
    let d = &out.diagnostics;
    assert!(d.iterations.is_empty(), "no program solved: {:?}", d.iterations);
    assert!(d.deadline.cut_short);
    assert!(matches!(out.status, PlanStatus::Degraded | PlanStatus::Unsafe), "{:?}", out.status);
    assert!(verified(&sc, &out), "the seed or the braking plan, verified");
}
