//! The safety distance `d_h` and the slacks of the collision rows (see `SafetySpec`):
//! `required <= d_h <= d_max` (fixed when equal), `0 <= zeta_h <= margin` and `xi_h >= 0` with
//! their linear penalties, and the reward C3 = `-(1/H) sum_h d_h` (metres) when the scheme uses
//! it.
//!
//! True value of C3 at a trajectory: `-(1/H) sum_h clamp(c_h - margin, required, d_max)`, the
//! safety distance the trajectory keeps (`c_h` the guarded clearance: the exact clearance, less
//! the planning margin of moving or uncertain obstacles), which is what the program's `d_h`
//! equals at its iterate.

use crate::problem::builder::{Affine, ProgramBuilder};
use crate::problem::{CostSlot, Evaluation, Layout, Stage, Term};

/// Bounds and penalties of the safety variables, and (when `reward` is set) the C3 cost.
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
        let spec = &stage.safety;
        let per_step = 1.0 / stage.horizon as f64;
        for h in 0..stage.horizon {
            let d = layout.safety[h];
            if spec.d_max > spec.required {
                program.bounds(d, spec.required, spec.d_max);
            } else {
                program.zero(&Affine::var(d, 1.0).plus(-spec.required));
            }
            if self.reward {
                program.linear_cost(d, -self.weight * per_step);
            }
            program.bounds(layout.band[h], 0.0, spec.margin);
            program.linear_cost(layout.band[h], spec.band_penalty);
            program.nonneg(&Affine::var(layout.slack[h], 1.0));
            program.linear_cost(layout.slack[h], spec.slack_penalty);
        }
    }

    fn value(&self, stage: &Stage, eval: &Evaluation) -> Option<f64> {
        if !self.reward {
            return None;
        }
        Some(-eval.guarded.iter().map(|c| stage.safety.kept(*c)).sum::<f64>() / stage.horizon as f64)
    }

    fn weight(&self) -> f64 {
        self.weight
    }
    fn slot(&self) -> CostSlot {
        CostSlot::Safety
    }
}
