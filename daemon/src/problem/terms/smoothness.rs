//! Control smoothness: `(1/H) sum_{h=0..H-1} ||u_h - u_{h-1}||^2`, with `u_{-1}` the control
//! applied now. Keeps the program strictly convex in the controls.

use crate::problem::builder::{Affine, ProgramBuilder};
use crate::problem::{CostSlot, Evaluation, Layout, Stage, Term};

/// The smoothness cost.
#[derive(Debug, Clone, Copy)]
pub struct Smoothness {
    /// Weight.
    pub weight: f64,
}

impl Term for Smoothness {
    fn name(&self) -> &'static str {
        "smoothness"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        let k = self.weight / stage.horizon as f64;
        for h in 0..stage.horizon {
            for i in 0..2 {
                let prev = if h == 0 {
                    Affine::constant(stage.u_prev[i])
                } else {
                    Affine::var(layout.controls[h - 1][i], 1.0)
                };
                program.square_cost(&Affine::var(layout.controls[h][i], 1.0).add_scaled(&prev, -1.0), k);
            }
        }
    }

    fn value(&self, stage: &Stage, eval: &Evaluation) -> Option<f64> {
        let mut prev = stage.u_prev;
        let mut total = 0.0;
        for u in &eval.controls {
            total += (u[0] - prev[0]).powi(2) + (u[1] - prev[1]).powi(2);
            prev = *u;
        }
        Some(total / stage.horizon as f64)
    }

    fn weight(&self) -> f64 {
        self.weight
    }
    fn slot(&self) -> CostSlot {
        CostSlot::Smoothness
    }
}
