//! The replan's time budget: a deadline counted from the moment [`Planner::plan`] was called,
//! what is left of it, and whether one more MM iteration fits.
//!
//! The rule: MM does not start an iteration that its running estimate says will overrun, and
//! Clarabel gets what remains (less the reserve for rolling out and verifying) as its time
//! limit, less one and a half of its interior-point iterations: Clarabel looks at its clock
//! only after each of them, so a solve stopped by its limit ends up to one iteration (and its
//! post-processing) late. The length of an interior-point iteration is learned from the solves
//! (Clarabel's time over its iterations plus one for the setup and first factorization; the
//! slowest recent, carried as below); on 64 obstacles one takes about 1.5 ms, and without the
//! headroom the replans that ran Clarabel to its limit ended 1-2 ms past a 10 ms deadline. The estimate of an iteration is the slowest one of this replan so far, and before the
//! first one the slowest first iteration the planner has seen recently (kept in the
//! [`Planner`], decaying so that one slow replan does not starve the following ones). The
//! memory decays at every replan, also at one that ran no iteration: a replan starved by the
//! estimate learns nothing new, so without that decay one slow first iteration (a load spike,
//! one crowded scene) would keep every later replan from optimising at all (measured: on 64
//! octagons with a 10 ms deadline, one iteration in 111 replans; issue 14). Work
//! before MM (pruning, the guide, the seeds) and after it (verification) counts against the same
//! deadline.
//!
//! [`Planner::plan`]: super::Planner::plan
//! [`Planner`]: super::Planner

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// What the deadline did to one replan (recorded in its diagnostics and carried on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default)]
pub struct DeadlineReport {
    /// The deadline in force, milliseconds (0 in records from before deadlines existed).
    pub deadline_ms: f64,
    /// MM stopped early for the deadline: an iteration was not started, or Clarabel was stopped
    /// by its time limit. The plan is then `Degraded` (reason `deadline`) when it verifies, the
    /// braking plan otherwise.
    pub cut_short: bool,
    /// The replan took longer than the deadline all the same (work that cannot be cut: one
    /// iteration's stamping, verification, a guide over very many obstacles).
    pub overran: bool,
}

/// Estimates of an iteration's wall time carried from replan to replan.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct IterationEstimate {
    first_ms: f64,
    /// The slowest recent interior-point iteration of Clarabel, milliseconds.
    ip_ms: f64,
}

impl IterationEstimate {
    /// Each replan's slowest first iteration is remembered; between replans the memory decays
    /// by this factor, so that the estimate follows a scene that became easier.
    const DECAY: f64 = 0.8;

    /// Learns from a replan whose first MM iteration took `ms`.
    pub(crate) fn observe_first(&mut self, ms: f64) {
        self.first_ms = (self.first_ms * Self::DECAY).max(ms);
    }

    /// Forgets a little after a replan that ran no iteration.
    pub(crate) fn decay(&mut self) {
        self.first_ms *= Self::DECAY;
    }

    /// Learns the length of an interior-point iteration from a replan's budget.
    pub(crate) fn observe_solves(&mut self, budget: &Budget) {
        self.ip_ms = (self.ip_ms * Self::DECAY).max(budget.ip_seen_ms);
    }
}

/// The budget of one replan.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Budget {
    started: Instant,
    deadline: Duration,
    /// The slowest iteration of this replan so far, or the carried estimate before the first.
    iteration_ms: f64,
    /// The carried estimate of an interior-point iteration.
    ip_carried_ms: f64,
    /// The slowest interior-point iteration of this replan's solves.
    ip_seen_ms: f64,
}

impl Budget {
    /// Time kept back at the end of the budget for rolling out and verifying the final iterate,
    /// as a share of the deadline.
    const RESERVE: f64 = 0.1;

    /// The budget of a replan that started at `started`, given `deadline` in all.
    pub(crate) fn new(started: Instant, deadline: Duration, estimate: IterationEstimate) -> Self {
        Self { started, deadline, iteration_ms: estimate.first_ms, ip_carried_ms: estimate.ip_ms, ip_seen_ms: 0.0 }
    }

    /// Records a Clarabel solve: `solver_ms` over `ip_iterations` interior-point iterations
    /// (one more counted for the setup and first factorization).
    pub(crate) fn observe_solve(&mut self, solver_ms: f64, ip_iterations: u32) {
        self.ip_seen_ms = self.ip_seen_ms.max(solver_ms / (f64::from(ip_iterations) + 1.0));
    }

    /// Milliseconds left for MM, the verification reserve taken off (never negative).
    pub(crate) fn remaining_ms(&self) -> f64 {
        let total = self.deadline.as_secs_f64() * 1e3 * (1.0 - Self::RESERVE);
        (total - self.started.elapsed().as_secs_f64() * 1e3).max(0.0)
    }

    /// Whether an iteration estimated from the slowest so far fits in what is left.
    pub(crate) fn affords_iteration(&self) -> bool {
        self.iteration_ms < self.remaining_ms()
    }

    /// Records an iteration that took `ms`.
    pub(crate) fn observe(&mut self, ms: f64) {
        self.iteration_ms = self.iteration_ms.max(ms);
    }

    /// Clarabel's time limit for the next solve, seconds: what is left for MM, less one and a
    /// half interior-point iterations (it may end that late).
    pub(crate) fn solver_time_limit_s(&self) -> f64 {
        (self.remaining_ms() - 1.5 * self.ip_carried_ms.max(self.ip_seen_ms)).max(0.0) * 1e-3
    }

    /// Whether the whole replan, as of now, took longer than the deadline.
    pub(crate) fn overran(&self) -> bool {
        self.started.elapsed() > self.deadline
    }

    /// The deadline, milliseconds.
    pub(crate) fn deadline_ms(&self) -> f64 {
        self.deadline.as_secs_f64() * 1e3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_iteration_is_not_started_when_the_slowest_so_far_does_not_fit() {
        let mut b = Budget::new(Instant::now(), Duration::from_millis(100), IterationEstimate::default());
        assert!(b.affords_iteration(), "nothing known yet, 90 ms left");
        b.observe(50.0);
        assert!(b.affords_iteration(), "50 ms fits in about 90");
        b.observe(95.0);
        assert!(!b.affords_iteration(), "95 ms does not fit in 90");
        assert!(b.solver_time_limit_s() <= 0.09 && b.solver_time_limit_s() > 0.0);
        // 20 interior-point iterations in 21 ms: 1 ms each, 1.5 ms of headroom.
        let before = b.solver_time_limit_s();
        b.observe_solve(21.0, 20);
        let after = b.solver_time_limit_s();
        assert!(before - after > 1.4e-3 && before - after < 1.6e-3, "{before} -> {after}");
    }

    #[test]
    fn an_expired_budget_leaves_nothing_and_has_overrun() {
        let b = Budget::new(
            Instant::now() - Duration::from_millis(20),
            Duration::from_millis(10),
            IterationEstimate::default(),
        );
        assert_eq!(b.remaining_ms(), 0.0);
        assert!(!b.affords_iteration());
        assert!(b.overran());
    }

    #[test]
    fn the_carried_estimate_decays_but_keeps_the_slowest_recent() {
        let mut e = IterationEstimate::default();
        e.observe_first(10.0);
        e.observe_first(2.0);
        assert_eq!(e.first_ms, 8.0);
        e.observe_first(20.0);
        assert_eq!(e.first_ms, 20.0);
        let b = Budget::new(Instant::now(), Duration::from_millis(15), e);
        assert!(!b.affords_iteration(), "a 20 ms first iteration does not fit in 13.5 ms");
        // Starved replans (no iteration observed) still decay it: 20 * 0.8^3 = 10.24 ms fits.
        for _ in 0..3 {
            e.decay();
        }
        let b = Budget::new(Instant::now(), Duration::from_millis(15), e);
        assert!(b.affords_iteration(), "{} ms after three starved replans", e.first_ms);
    }
}
