//! The safety distance `d_h` and its slack: `d_min <= d_h <= d_max` (equal bounds for a fixed
//! distance), `xi_h >= 0` with the exact penalty `rho sum_h xi_h`, and the reward
//! C3 = `-(1/H) sum_h d_h` (metres) when the scheme uses it.
//!
//! True value of C3 at a trajectory: `-(1/H) sum_h min(d_max, clearance_h)`, the largest safety
//! distance the trajectory actually keeps (clearance is the exact distance to the nearest
//! obstacle).

use crate::problem::builder::{Affine, ProgramBuilder};
use crate::problem::{Evaluation, Layout, Stage, Term};

/// Bounds of `d_h`, the slack's penalty, and (when `reward` is set) the C3 cost.
#[derive(Debug, Clone, Copy)]
pub struct SafetyDistance {
    /// Whether C3 is in the objective.
    pub reward: bool,
    /// alpha3.
    pub weight: f64,
}

impl Term for SafetyDistance {
    fn name(&self) -> &'static str {
        "safety"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        let (lo, hi) = stage.safety_range;
        let per_step = 1.0 / stage.horizon as f64;
        for h in 0..stage.horizon {
            let d = layout.safety[h];
            if hi > lo {
                program.bounds(d, lo, hi);
            } else {
                program.zero(&Affine::var(d, 1.0).plus(-lo));
            }
            if self.reward {
                program.linear_cost(d, -self.weight * per_step);
            }
            let xi = layout.slack[h];
            program.nonneg(&Affine::var(xi, 1.0));
            program.linear_cost(xi, stage.slack_penalty);
        }
    }

    fn value(&self, stage: &Stage, eval: &Evaluation) -> Option<f64> {
        if !self.reward {
            return None;
        }
        let hi = stage.safety_range.1;
        Some(-eval.clearance.iter().map(|c| c.min(hi)).sum::<f64>() / stage.horizon as f64)
    }

    fn weight(&self) -> f64 {
        self.weight
    }
}
