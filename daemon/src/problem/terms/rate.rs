//! C1, communication: `-(1/H) sum_{h=1..H} sum_k Gamma_{k,h}` (bit/s/Hz), maximised through the
//! surrogate `Gamma~` of [`super::link_rate`]. Requires the link to be stamped first.

use crate::problem::builder::ProgramBuilder;
use crate::problem::{CostSlot, Evaluation, Layout, Stage, Term};

/// The communication term.
#[derive(Debug, Clone, Copy)]
pub struct Rate {
    /// alpha1.
    pub weight: f64,
}

impl Term for Rate {
    fn name(&self) -> &'static str {
        "rate"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        assert_eq!(layout.rate.len(), stage.sensors.len(), "the rate link must be stamped before the rate term");
        let k = -self.weight / stage.horizon as f64;
        for gammas in &layout.rate {
            for g in gammas {
                program.affine_cost(g, k);
            }
        }
    }

    fn value(&self, stage: &Stage, eval: &Evaluation) -> Option<f64> {
        Some(-eval.rates.iter().flatten().sum::<f64>() / stage.horizon as f64)
    }

    fn weight(&self) -> f64 {
        self.weight
    }
    fn slot(&self) -> CostSlot {
        CostSlot::Rate
    }
}
