//! The outcome of a solve in brief: what a trace keeps of every solve, with or without its plan.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::plan_digest::plan_digest;
use crate::planner::progress::Progress;
use crate::planner::{DeadlineReport, ObjectiveBreakdown, PlanOutcome, PlanStatus, SeedKind};

/// How a solve ended, in numbers: the status and its reason, what the progress monitor judged,
/// the objective's terms, how much work it took, what the deadline did, the plan's smallest
/// clearance, and the digest of the plan itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct OutcomeBrief {
    /// How it ended (with the reason where the status has one).
    pub status: PlanStatus,
    /// The progress monitor's judgement at this replan.
    pub progress: Progress,
    /// Which seed started MM (or which recovery plan was taken).
    pub seed: SeedKind,
    /// The objective's terms at the returned plan.
    pub objective: ObjectiveBreakdown,
    /// MM iterations run.
    pub mm_iterations: usize,
    /// Interior-point iterations, summed over the MM iterations.
    pub ip_iterations: u64,
    /// Whether MM met its stopping rule.
    pub converged: bool,
    /// Obstacles within reach of the horizon.
    pub obstacles_in_reach: usize,
    /// Wall time of the replan, milliseconds.
    pub solve_ms: f64,
    /// Of it, time inside Clarabel, milliseconds (summed over the MM iterations).
    pub solver_ms: f64,
    /// What the deadline did.
    pub deadline: DeadlineReport,
    /// The smallest exact clearance over the plan's steps, metres; `null` when nothing is in
    /// the world (the clearance is then infinite) or the plan has no step.
    pub min_clearance_m: Option<f64>,
    /// Whether the replan tracked the guide's path (a detour after a standstill).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub detour: bool,
    /// Passages closed to the guide so far on this mission.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub blocked_passages: usize,
    /// The most (obstacle, step) pairs a stage left out for `max_pairs_per_step`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub pairs_left_out: usize,
    /// Rounds of repair of a plan that dipped between two steps only (absent when none ran).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub repair_rounds: usize,
    /// The plan's digest ([`plan_digest`]): 16 hex digits of FNV-1a 64 over its numbers' bits.
    #[schemars(pattern(r"^[0-9a-f]{16}$"))]
    pub plan_digest: String,
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

impl OutcomeBrief {
    /// The brief of a whole outcome.
    pub fn of(o: &PlanOutcome) -> Self {
        let d = &o.diagnostics;
        let min = o.plan.clearance.iter().copied().fold(f64::INFINITY, f64::min);
        Self {
            status: o.status.clone(),
            progress: d.progress.clone(),
            seed: d.seed,
            objective: d.objective,
            mm_iterations: d.iterations.len(),
            ip_iterations: d.iterations.iter().map(|i| u64::from(i.solver_iterations)).sum(),
            converged: d.converged,
            obstacles_in_reach: d.obstacles_in_reach,
            solve_ms: d.solve_ms,
            solver_ms: d.iterations.iter().map(|i| i.solver_ms).sum(),
            deadline: d.deadline,
            min_clearance_m: min.is_finite().then_some(min),
            detour: d.detour,
            blocked_passages: d.blocked_passages,
            pairs_left_out: d.pairs_left_out,
            repair_rounds: d.repair_rounds,
            plan_digest: plan_digest(&o.plan),
        }
    }
}
