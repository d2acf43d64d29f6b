//! The closed loop from a simulated lidar through the perception crate (issue 24): on
//! `factory-traffic` the planner sees the static map and what perception makes of each scan (no
//! true mover shape, no true velocity), and every shape-accurate scheme reaches the goal with no
//! contact under the continuous check against the truth.

use cldnav::planner::scheme::Scheme;
use cldnav::scenario::Scenario;
use cldnav::sim::closed_loop::{run, EndReason, RunLimits, Sensing};

#[test]
fn factory_traffic_from_lidar_reaches_the_goal_without_contact() {
    let base = Scenario::load("factory-traffic").expect("built in");
    let limits = RunLimits { sensing: Sensing::Lidar { mapped: true }, ..RunLimits::default() };
    for scheme in [Scheme::Obca, Scheme::Rda, Scheme::RdaCommu, Scheme::Cld] {
        let mut sc = base.clone();
        sc.mission.scheme = scheme;
        let r = run(&sc, &limits, |_, _, _| {});
        let contact = r.steps.iter().find(|s| s.collided()).map(|s| (s.time_s, s.contact()));
        assert_eq!(r.end, EndReason::Goal, "{}: contact {contact:?}", scheme.name());
    }
}
