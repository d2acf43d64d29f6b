//! A robot already closer than `d_min` to an obstacle, but not touching it (braked into it,
//! pushed, or the obstacle appeared), must still get a plan that moves: one that never comes
//! closer than it is now, to within the between-step check's resolution. With the threshold at
//! exactly its clearance now, no plan's first interval could be certified (it starts at the
//! threshold, and the bound is up to the resolution conservative), and such a robot stood still
//! for good (found in closed loop: braked to 0.09 m of a rack, `Unsafe` ever after).

use cldnav::model::geometry::{ConvexPolygon2, Vec2};
use cldnav::planner::{PlanStatus, Planner, Snapshot, WarmStart};
use cldnav::scenario::Scenario;

#[test]
fn a_robot_inside_d_min_but_clear_gets_a_plan_that_moves_away() {
    let mut sc = Scenario::load("factory").expect("the built-in scenario is valid");
    // The factory robot is 0.6 m x 0.4 m about its pose (1, 5), heading +x: its back runs at
    // x = 0.7. A box behind it, 0.09 m away (d_min is 0.1 m); the way ahead is free.
    let behind = ConvexPolygon2::rectangle(Vec2::new(0.61 - 0.15, 5.0), Vec2::new(0.3, 1.0), 0.0).expect("a box");
    sc.obstacles = vec![behind];
    sc.obstacle_names = vec!["behind".into()];
    let ledger = sc.mission.empty_ledger();
    let snap = Snapshot::new(sc.start_state(), &sc.obstacles, &sc.mission, &ledger);
    let out = Planner::new().plan(&snap, &mut WarmStart::default());
    assert!(matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded), "{:?}", out.status);
    let end = out.plan.states.last().expect("a plan");
    assert!(end[0] - sc.start[0] > 0.5, "the plan drives away: ends at {end:?}");
    let lowest = out.plan.clearance.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(lowest >= 0.09 - 1e-3, "never more than the resolution closer than now: {lowest}");
}
