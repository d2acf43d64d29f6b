//! Control box and rate limits: `u_min <= u_h <= u_max`, `|u_h - u_{h-1}| <= rate T0`, including
//! the step from the control applied now.

use crate::problem::builder::{Affine, ProgramBuilder};
use crate::problem::{Layout, Stage, Term};

/// Box and rate limits as inequality rows.
#[derive(Debug, Clone, Copy, Default)]
pub struct InputBounds;

impl Term for InputBounds {
    fn name(&self) -> &'static str {
        "input_bounds"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        let lim = &stage.limits;
        for h in 0..stage.horizon {
            for i in 0..2 {
                let u = layout.controls[h][i];
                program.bounds(u, lim.min[i], lim.max[i]);
                let step = lim.rate[i] * stage.dt;
                let prev = if h == 0 {
                    Affine::constant(stage.u_prev[i])
                } else {
                    Affine::var(layout.controls[h - 1][i], 1.0)
                };
                let delta = Affine::var(u, 1.0).add_scaled(&prev, -1.0);
                program.nonneg(&delta.clone().plus(step));
                program.nonneg(&Affine::default().add_scaled(&delta, -1.0).plus(step));
            }
        }
    }
}
