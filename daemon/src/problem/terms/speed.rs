//! Speed tracking (RDA's `w_u ||v - v_ref||^2`): `(1/H) sum_{h=0..H-1} (v_h - v^r_h)^2`.
//! Without it a re-projected reference makes slow driving cheap and the robot lingers.

use crate::problem::builder::{Affine, ProgramBuilder};
use crate::problem::{CostSlot, Evaluation, Layout, Stage, Term};

/// The speed-tracking cost.
#[derive(Debug, Clone, Copy)]
pub struct Speed {
    /// Weight.
    pub weight: f64,
}

impl Term for Speed {
    fn name(&self) -> &'static str {
        "speed"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        let k = self.weight / stage.horizon as f64;
        for h in 0..stage.horizon {
            program.square_cost(&Affine::var(layout.controls[h][0], 1.0).plus(-stage.speeds[h]), k);
        }
    }

    fn value(&self, stage: &Stage, eval: &Evaluation) -> Option<f64> {
        let total: f64 = (0..stage.horizon).map(|h| (eval.controls[h][0] - stage.speeds[h]).powi(2)).sum();
        Some(total / stage.horizon as f64)
    }

    fn weight(&self) -> f64 {
        self.weight
    }
    fn slot(&self) -> CostSlot {
        CostSlot::Speed
    }
}
