//! `planner.between_step_rows`: the replans of the factory loop that repair a plan dipping
//! between two steps need no repair once the interval before each close pair is in the program.

use cldnav::bench::replan::closed_loop_cases;
use cldnav::planner::settings::Deadline;
use cldnav::planner::{PlanOutcome, Planner, Snapshot};
use cldnav::scenario::Scenario;

fn replan(sc: &Scenario, case: &cldnav::bench::replan::ReplanCase, planner: &mut Planner) -> PlanOutcome {
    let mut warm = case.warm.clone();
    let snap = Snapshot::new(case.state, &sc.obstacles, &sc.mission, &case.ledger);
    planner.plan(&snap, &mut warm)
}

#[test]
fn the_replans_that_repair_a_dip_need_no_repair_with_the_interval_in_the_program() {
    let mut off = Scenario::load("factory").expect("the built-in scenario is valid");
    // In simulated time: a wall-clock deadline would make the loop depend on this machine.
    off.mission.settings.set_deadline(Deadline::Off).expect("off is a valid deadline");
    assert!(!off.mission.settings.between_step_rows, "off by default");
    let mut on = off.clone();
    on.mission.settings.between_step_rows = true;
    let mut planner = Planner::new();
    let cases = closed_loop_cases(&off, 600);
    let repaired: Vec<usize> =
        (0..cases.len()).filter(|&i| replan(&off, &cases[i], &mut planner).diagnostics.repair_rounds > 0).collect();
    // Measured: 3 of the loop's 123 replans (docs/replan-speed.md).
    assert!(!repaired.is_empty(), "no replan of the factory loop repairs a dip: the test shows nothing");
    for &i in &repaired {
        let out = replan(&on, &cases[i], &mut planner);
        let rounds = out.diagnostics.repair_rounds;
        assert_eq!(
            rounds,
            0,
            "replan {i} still repairs ({:?}, {} MM iterations)",
            out.status,
            out.diagnostics.iterations.len()
        );
    }
}
