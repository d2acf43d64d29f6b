//! The replan's time budget: a deadline counted from the moment [`Planner::plan`] was called,
//! what is left of it, and whether one more MM iteration, and its solve, fit.
//!
//! The rules (the measurements behind each: docs/replan-speed.md, section "The deadline's
//! rules: the figures behind them"):
//! - MM does not start an iteration that its running estimate says will overrun. The estimate
//!   is the slowest iteration of this replan so far, and before the first one the slowest first
//!   iteration the planner has seen recently (kept in the [`Planner`], decaying).
//! - A stamped program is not handed to Clarabel unless its solve is predicted to fit in what
//!   is left: Clarabel's setup and first factorization cannot be interrupted (it looks at its
//!   clock only after each interior-point iteration) and take milliseconds on a large program,
//!   so a solve started too late overruns the deadline and returns nothing. Costs are learned
//!   per interior-point iteration and unit of program size ([`ProgramSize::work_units`]), so
//!   that one learned figure holds for programs of very different sizes. The setup
//!   ([`SETUP_IP_ITERATIONS`]) must fit at the slowest recent cost, the whole solve
//!   ([`EXPECTED_IP_ITERATIONS`] + 1) at the typical one (the cheapest of the last replan that
//!   solved): predicting the whole solve at the slowest starves MM (`affords_solve` says why).
//!   Before any solve has been seen the cost is [`PRIOR_RATE_NS`], and only the setup has to
//!   fit: the first solve is then tried, stopped at the deadline's instant if need be, and
//!   teaches the cost.
//! - Clarabel is stopped at an instant (a termination callback, checked after each of its
//!   interior-point iterations): what remains less one and a half interior-point iterations of
//!   the program at hand (a solve stopped there ends up to one iteration late) and 1.25 times the
//!   expected evaluation of its candidate (learned per unit of size like the solve: it grows
//!   with the pairs). Not Clarabel's own time limit: it counts from the start of its iterations
//!   and leaves out its setup, so a solve it stops can end past the deadline.
//! - The end of the budget is kept for verifying the final iterate: a tenth of the deadline, or
//!   1.25 times the slowest recent verification when that is more.
//!
//! Every learned figure but the typical cost is the slowest recent one, and each decays at
//! every replan (by [`IterationEstimate::DECAY`]), also at one that ran no iteration or no
//! solve: a replan starved by an estimate learns nothing new, so without that decay one slow
//! replan (a load spike, one crowded scene) would keep every later replan from optimising at
//! all. The slowest cost per unit of size decays no lower than the lowest a replan has shown:
//! it is the machine's, not the scene's (the scene's size is counted apart), and decayed
//! towards zero it lets programs that cannot finish be started again, to overrun. Work before
//! MM (pruning, the guide, the seeds) counts against the same deadline.
//!
//! [`Planner::plan`]: super::Planner::plan
//! [`Planner`]: super::Planner
//! [`ProgramSize::work_units`]: crate::problem::builder::ProgramSize::work_units

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// Interior-point iterations a solve is predicted to take: about the median of the factory and
/// 64-octagon runs (docs/replan-speed.md, section "The deadline's rules: the figures behind
/// them"). A solve that needs more is stopped at the deadline's instant; a prediction is only to
/// avoid starting solves that cannot finish.
pub(crate) const EXPECTED_IP_ITERATIONS: f64 = 20.0;
/// Clarabel's setup and first factorization, in interior-point iterations (the setup alone was
/// 12.5 % of a solve of 21 iterations, docs/solver-settings.md; one more for the factorization).
pub(crate) const SETUP_IP_ITERATIONS: f64 = 3.0;
/// The cost of an interior-point iteration per unit of program size, nanoseconds, assumed
/// before any solve was seen: about twice the slowest seen on the project's machine
/// (docs/replan-speed.md, section "The deadline's rules: the figures behind them"), so that a
/// machine twice as slow is still not surprised by its first solve.
pub(crate) const PRIOR_RATE_NS: f64 = 200.0;

/// What the deadline did to one replan (recorded in its diagnostics and carried on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default)]
pub struct DeadlineReport {
    /// The deadline in force, milliseconds (0 in records from before deadlines existed).
    pub deadline_ms: f64,
    /// MM stopped early for the deadline: an iteration was not started, a program was not
    /// solved, or Clarabel was stopped at the deadline's instant. The plan is then `Degraded`
    /// (reason `deadline`) when it verifies, the braking plan otherwise.
    pub cut_short: bool,
    /// The replan took longer than the deadline all the same (work that cannot be cut: one
    /// iteration's stamping, verification, a guide over very many obstacles).
    pub overran: bool,
}

/// Estimates carried from replan to replan (each the slowest recent, decaying).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct IterationEstimate {
    /// A replan's first MM iteration, milliseconds.
    first_ms: f64,
    /// An interior-point iteration per unit of program size, nanoseconds (0: none seen yet).
    rate_ns: f64,
    /// The lowest of the replans' `rate_ns` seen so far: the decay stops there (0: none seen).
    rate_floor_ns: f64,
    /// The cheapest interior-point iteration of the last replan that solved a program, per unit
    /// of size, nanoseconds, decaying at replans that solve none (0: none seen yet).
    rate_typical_ns: f64,
    /// Rolling out and verifying a final iterate, milliseconds.
    verify_ms: f64,
    /// Rolling out and evaluating a solve's candidate, nanoseconds per unit of program size.
    evaluate_ns: f64,
}

impl IterationEstimate {
    /// Each replan's slowest figures are remembered; between replans the memory decays by this
    /// factor, so that the estimate follows a scene that became easier.
    const DECAY: f64 = 0.8;

    /// Learns from a replan whose first MM iteration took `ms`.
    pub(crate) fn observe_first(&mut self, ms: f64) {
        self.first_ms = (self.first_ms * Self::DECAY).max(ms);
    }

    /// Forgets a little after a replan that ran no iteration.
    pub(crate) fn decay(&mut self) {
        self.first_ms *= Self::DECAY;
    }

    /// Learns the cost of an interior-point iteration and of the verification from a replan's
    /// budget (and forgets a little of what it knew).
    pub(crate) fn observe_solves(&mut self, budget: &Budget) {
        let seen = budget.rate_seen_ns;
        if seen > 0.0 {
            self.rate_floor_ns = if self.rate_floor_ns > 0.0 { self.rate_floor_ns.min(seen) } else { seen };
        }
        self.rate_ns = (self.rate_ns * Self::DECAY).max(seen).max(self.rate_floor_ns);
        self.rate_typical_ns =
            if budget.rate_low_ns.is_finite() { budget.rate_low_ns } else { self.rate_typical_ns * Self::DECAY };
        self.verify_ms = (self.verify_ms * Self::DECAY).max(budget.verify_seen_ms);
        self.evaluate_ns = (self.evaluate_ns * Self::DECAY).max(budget.evaluate_seen_ns);
    }
}

/// The budget of one replan.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Budget {
    started: Instant,
    deadline: Duration,
    /// The slowest iteration of this replan so far, or the carried estimate before the first.
    iteration_ms: f64,
    /// The carried estimates of an interior-point iteration's cost and of a verification.
    carried: IterationEstimate,
    /// The costliest interior-point iteration of this replan's solves, ns per unit of size.
    rate_seen_ns: f64,
    /// The cheapest, ns per unit of size (infinite: no solve yet).
    rate_low_ns: f64,
    /// The slowest verification of this replan, milliseconds.
    verify_seen_ms: f64,
    /// The slowest evaluation of a candidate in this replan, nanoseconds per unit of size.
    evaluate_seen_ns: f64,
}

impl Budget {
    /// The least time kept back at the end of the budget for rolling out and verifying the
    /// final iterate, as a share of the deadline.
    const RESERVE: f64 = 0.1;
    /// The reserve is at least this many times the slowest recent verification.
    const VERIFY_MARGIN: f64 = 1.25;

    /// The budget of a replan that started at `started`, given `deadline` in all.
    pub(crate) fn new(started: Instant, deadline: Duration, estimate: IterationEstimate) -> Self {
        Self {
            started,
            deadline,
            iteration_ms: estimate.first_ms,
            carried: estimate,
            rate_seen_ns: 0.0,
            rate_low_ns: f64::INFINITY,
            verify_seen_ms: 0.0,
            evaluate_seen_ns: 0.0,
        }
    }

    /// Records a Clarabel solve of a program of `units` ([`ProgramSize::work_units`]):
    /// `solver_ms` over `ip_iterations` interior-point iterations (one more counted for the
    /// setup and first factorization). A solve stopped before its first iteration teaches
    /// nothing about an iteration and is not counted.
    ///
    /// [`ProgramSize::work_units`]: crate::problem::builder::ProgramSize::work_units
    pub(crate) fn observe_solve(&mut self, solver_ms: f64, ip_iterations: u32, units: usize) {
        if ip_iterations > 0 && units > 0 {
            let rate = solver_ms * 1e6 / ((f64::from(ip_iterations) + 1.0) * units as f64);
            self.rate_seen_ns = self.rate_seen_ns.max(rate);
            self.rate_low_ns = self.rate_low_ns.min(rate);
        }
    }

    /// Records a verification (roll-out and check of an iterate) that took `ms`.
    pub(crate) fn observe_verification(&mut self, ms: f64) {
        self.verify_seen_ms = self.verify_seen_ms.max(ms);
    }

    /// Records the evaluation of the candidate of a program of `units` (roll-out, true merit)
    /// that took `ms`.
    pub(crate) fn observe_evaluation(&mut self, ms: f64, units: usize) {
        if units > 0 {
            self.evaluate_seen_ns = self.evaluate_seen_ns.max(ms * 1e6 / units as f64);
        }
    }

    /// Milliseconds kept back for verifying the final iterate.
    fn reserve_ms(&self) -> f64 {
        let verify = self.carried.verify_ms.max(self.verify_seen_ms);
        (Self::RESERVE * self.deadline_ms()).max(Self::VERIFY_MARGIN * verify)
    }

    /// Milliseconds that evaluating the candidate of a program of `units` is expected to take.
    fn evaluation_ms(&self, units: usize) -> f64 {
        Self::VERIFY_MARGIN * self.carried.evaluate_ns.max(self.evaluate_seen_ns) * units as f64 * 1e-6
    }

    /// Milliseconds left for MM, the verification reserve taken off (never negative).
    pub(crate) fn remaining_ms(&self) -> f64 {
        (self.deadline_ms() - self.reserve_ms() - self.started.elapsed().as_secs_f64() * 1e3).max(0.0)
    }

    /// Whether an iteration estimated from the slowest so far fits in what is left.
    pub(crate) fn affords_iteration(&self) -> bool {
        self.iteration_ms < self.remaining_ms()
    }

    /// Records an iteration that took `ms`.
    pub(crate) fn observe(&mut self, ms: f64) {
        self.iteration_ms = self.iteration_ms.max(ms);
    }

    /// The slowest recent cost of an interior-point iteration, ns per unit of program size, or
    /// the prior before any solve was seen.
    fn rate_ns(&self) -> f64 {
        let learned = self.carried.rate_ns.max(self.rate_seen_ns);
        if learned > 0.0 {
            learned
        } else {
            PRIOR_RATE_NS
        }
    }

    /// The typical cost of an interior-point iteration, ns per unit of size: the cheapest of this
    /// replan's solves, or of the last replan that solved one (decayed since); `None` before any.
    fn typical_rate_ns(&self) -> Option<f64> {
        if self.rate_low_ns.is_finite() {
            Some(self.rate_low_ns)
        } else {
            (self.carried.rate_typical_ns > 0.0).then_some(self.carried.rate_typical_ns)
        }
    }

    /// Whether a program of `units` is worth handing to Clarabel: its setup fits in its time
    /// limit at the slowest recent cost (the setup cannot be interrupted), and, once a cost has
    /// been learned, the whole solve fits at the typical one (the cheapest of the last replan
    /// that solved). The whole solve is predicted at the typical cost, not the slowest: a
    /// prediction that errs long starves MM on a history of slow solves (evidence:
    /// docs/replan-speed.md, the table "Kept", row "the whole solve predicted at the typical
    /// cost"), one that errs short only starts a solve that is then stopped at the deadline's
    /// instant.
    pub(crate) fn affords_solve(&self, units: usize) -> bool {
        let limit_ms = self.solve_window_ms(units);
        let setup_fits = SETUP_IP_ITERATIONS * self.rate_ns() * units as f64 * 1e-6 <= limit_ms;
        let solve_fits = match self.typical_rate_ns() {
            Some(typical) => (EXPECTED_IP_ITERATIONS + 1.0) * typical * units as f64 * 1e-6 <= limit_ms,
            None => true,
        };
        setup_fits && solve_fits
    }

    /// The milliseconds a solve of a program of `units` may take from now, its setup included:
    /// what is left for MM, less one and a half of its interior-point iterations (Clarabel
    /// looks at the clock only after each, so it may end that late) and the evaluation of its
    /// candidate.
    pub(crate) fn solve_window_ms(&self, units: usize) -> f64 {
        let headroom_ms = 1.5 * self.rate_ns() * units as f64 * 1e-6 + self.evaluation_ms(units);
        (self.remaining_ms() - headroom_ms).max(0.0)
    }

    /// The instant at which a solve of a program of `units` that starts now is stopped
    /// ([`ProgramBuilder::solve_until`]).
    ///
    /// [`ProgramBuilder::solve_until`]: crate::problem::builder::ProgramBuilder::solve_until
    pub(crate) fn solver_stop_at(&self, units: usize) -> Instant {
        // The window is finite and not negative; were it not, stopping at once is the safe side.
        let window = Duration::try_from_secs_f64(self.solve_window_ms(units) * 1e-3).unwrap_or(Duration::ZERO);
        Instant::now() + window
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
        assert!(b.solve_window_ms(1000) <= 90.0 && b.solve_window_ms(1000) > 0.0);
    }

    #[test]
    fn a_solve_is_started_only_when_it_is_predicted_to_fit() {
        let mut b = Budget::new(Instant::now(), Duration::from_millis(10), IterationEstimate::default());
        // Nothing learned: the prior (200 ns per unit and iteration), and only the setup must
        // fit. 5,000 units: setup 3 ms, headroom 1.5 ms, 9 ms left.
        assert!(b.affords_solve(5_000));
        assert!(!b.affords_solve(20_000), "a 12 ms setup does not fit in 9 ms");
        // 20 interior-point iterations of 5,000 units in 10.5 ms: 100 ns per unit and iteration.
        let before = b.solve_window_ms(5_000);
        b.observe_solve(10.5, 20, 5_000);
        let after = b.solve_window_ms(5_000);
        assert!(after - before > 0.7 && after - before < 0.8, "headroom 1.5 -> 0.75 ms: {before} -> {after}");
        assert!(!b.affords_solve(5_000), "a whole solve, 10.5 ms, does not fit in 9 ms");
        assert!(b.affords_solve(2_000), "a whole solve of 2,000 units, 4.2 ms, fits");
        // A solve stopped before its first iteration teaches nothing about an iteration.
        b.observe_solve(50.0, 0, 5_000);
        assert!(b.affords_solve(2_000));
        // The rate is carried to the next replan.
        let mut e = IterationEstimate::default();
        e.observe_solves(&b);
        let next = Budget::new(Instant::now(), Duration::from_millis(10), e);
        assert!(!next.affords_solve(5_000) && next.affords_solve(2_000));
    }

    /// Predicting the whole solve at the slowest recent cost starved MM: one slow solve kept
    /// every later one from starting although they fitted.
    #[test]
    fn a_slow_solve_does_not_keep_the_typical_ones_from_starting() {
        let mut e = IterationEstimate::default();
        let mut b = Budget::new(Instant::now(), Duration::from_millis(10), e);
        b.observe_solve(25.2, 20, 4_000); // 300 ns per unit and iteration
        b.observe_solve(5.88, 20, 4_000); // 70 ns
        e.observe_solves(&b);
        let next = Budget::new(Instant::now(), Duration::from_millis(10), e);
        // Setup at 300 ns: 3.6 ms; headroom 1.8 ms, so 7.2 ms of limit; the whole solve at the
        // typical 70 ns: 5.9 ms (at the slowest it would be 25 ms).
        assert!(next.affords_solve(4_000));
        assert!(!next.affords_solve(8_000), "setup 7.2 ms and a whole solve of 11.8 ms do not fit");
        // Replans that solve nothing let the typical cost decay, so MM is tried again.
        let mut starved = e;
        starved.observe_solves(&Budget::new(Instant::now(), Duration::from_millis(10), starved));
        assert!((starved.rate_typical_ns - 56.0).abs() < 1e-9, "{}", starved.rate_typical_ns);
    }

    #[test]
    fn the_cost_of_an_iteration_decays_no_lower_than_the_lowest_seen() {
        let mut e = IterationEstimate::default();
        let mut b = Budget::new(Instant::now(), Duration::from_millis(10), e);
        b.observe_solve(10.5, 20, 5_000); // 100 ns
        e.observe_solves(&b);
        let mut b = Budget::new(Instant::now(), Duration::from_millis(10), e);
        b.observe_solve(31.5, 20, 5_000); // 300 ns: a slow replan
        e.observe_solves(&b);
        assert_eq!(e.rate_ns, 300.0);
        for _ in 0..20 {
            e.observe_solves(&Budget::new(Instant::now(), Duration::from_millis(10), e));
        }
        assert_eq!(e.rate_ns, 100.0, "starved replans decay it to the lowest seen, not to zero");
    }

    #[test]
    fn the_reserve_is_a_tenth_of_the_deadline_or_more_after_a_slow_verification() {
        let mut b = Budget::new(Instant::now(), Duration::from_millis(10), IterationEstimate::default());
        assert!(b.remaining_ms() > 8.9 && b.remaining_ms() <= 9.0, "{}", b.remaining_ms());
        b.observe_verification(3.0);
        assert!(b.remaining_ms() > 6.1 && b.remaining_ms() <= 6.25, "{}", b.remaining_ms());
        let mut e = IterationEstimate::default();
        e.observe_solves(&b);
        let next = Budget::new(Instant::now(), Duration::from_millis(10), e);
        assert!(next.remaining_ms() > 6.1 && next.remaining_ms() <= 6.25, "carried: {}", next.remaining_ms());
        e.observe_solves(&Budget::new(Instant::now(), Duration::from_millis(10), IterationEstimate::default()));
        let later = Budget::new(Instant::now(), Duration::from_millis(10), e);
        assert!(
            later.remaining_ms() > 6.9 && later.remaining_ms() <= 7.0,
            "decayed to 2.4 ms: {}",
            later.remaining_ms()
        );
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
