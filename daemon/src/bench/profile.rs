//! `cldnav bench profile`: every replan of a closed-loop run re-solved from its recorded warm
//! start, with its MM iterations, slowest first; or one replan's whole outcome.

use crate::planner::{PlanOutcome, Planner, Snapshot};
use crate::scenario::Scenario;

use super::replan::closed_loop_cases;

/// Replans recorded along the closed loop (at most; the run usually reaches the goal first).
pub const MAX_STEPS: usize = 400;

/// One re-solved replan.
#[derive(Debug, Clone)]
pub struct ProfiledReplan {
    /// Its index along the closed loop (0 is the first replan).
    pub case: usize,
    /// What the planner returned.
    pub outcome: PlanOutcome,
}

impl ProfiledReplan {
    /// One line: index, solve time, status, seed, convergence, and per MM iteration
    /// `<IP iterations>[!]:<solver ms>/<iteration ms>ms[x]` (`!`: the solver did not end
    /// `Solved`; `x`: the step was rejected).
    pub fn line(&self) -> String {
        let d = &self.outcome.diagnostics;
        let its: Vec<String> = d
            .iterations
            .iter()
            .map(|it| {
                format!(
                    "{}{}:{:.1}/{:.1}ms{}",
                    it.solver_iterations,
                    if it.solver_status.is_solved() { "" } else { "!" },
                    it.solver_ms,
                    it.solve_ms,
                    if it.accepted { "" } else { "x" }
                )
            })
            .collect();
        format!(
            "{:3} {:6.1}ms {} seed={} conv={} {}",
            self.case,
            d.solve_ms,
            self.outcome.status.name(),
            d.seed.name(),
            d.converged,
            its.join(" ")
        )
    }
}

/// Drives `scenario` in closed loop (at most [`MAX_STEPS`] replans), then re-solves every replan
/// with `planner` from its recorded warm start. Returns them in closed-loop order.
pub fn profile(scenario: &Scenario, planner: &mut Planner) -> Vec<ProfiledReplan> {
    let cases = closed_loop_cases(scenario, MAX_STEPS);
    cases
        .iter()
        .enumerate()
        .map(|(case, c)| {
            let snap = Snapshot::new(c.state, &scenario.obstacles, &scenario.mission, &c.ledger);
            let mut warm = c.warm.clone();
            ProfiledReplan { case, outcome: planner.plan(&snap, &mut warm) }
        })
        .collect()
}

/// Sorts replans slowest first (by total solve time).
pub fn slowest_first(replans: &mut [ProfiledReplan]) {
    replans.sort_by(|a, b| b.outcome.diagnostics.solve_ms.total_cmp(&a.outcome.diagnostics.solve_ms));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::WarmStart;

    /// A profile row names its replan, its status and one entry per MM iteration.
    #[test]
    fn a_row_has_one_entry_per_mm_iteration() {
        let sc = Scenario::load("factory").expect("built-in scenario");
        let ledger = sc.mission.empty_ledger();
        let snap = Snapshot::new(sc.start_state(), &sc.obstacles, &sc.mission, &ledger);
        let outcome = Planner::new().plan(&snap, &mut WarmStart::default());
        let iterations = outcome.diagnostics.iterations.len();
        let row = ProfiledReplan { case: 7, outcome };
        let line = row.line();
        assert!(line.starts_with("  7 "), "{line}");
        assert!(line.contains(row.outcome.status.name()) && line.contains("seed="), "{line}");
        assert_eq!(line.matches("ms").count(), 1 + iterations, "{line}");
    }
}
