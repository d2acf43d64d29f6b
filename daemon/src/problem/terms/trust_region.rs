//! Trust region: `|x_h - x*_h|, |y_h - y*_h| <= Delta_p` and `|theta_h - theta*_h| <= Delta_theta`.
//!
//! The collision rows are conservative only for the rotation change they are charged for, and
//! the linearized dynamics are accurate only near the iterate; the trust region bounds both and
//! shrinks when a step does not improve the true merit.

use crate::problem::builder::ProgramBuilder;
use crate::problem::{Layout, Stage, Term};

/// Box trust region around the iterate's states.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrustRegionBox;

impl Term for TrustRegionBox {
    fn name(&self) -> &'static str {
        "trust_region"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        for h in 1..=stage.horizon {
            let s = stage.iterate.states[h];
            let star = [s[0] - stage.origin.x, s[1] - stage.origin.y, s[2]];
            let widths = [stage.trust.position, stage.trust.position, stage.trust.heading];
            for i in 0..3 {
                program.bounds(layout.states[h - 1][i], star[i] - widths[i], star[i] + widths[i]);
            }
        }
    }
}
