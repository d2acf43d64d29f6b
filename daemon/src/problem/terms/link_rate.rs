//! The rate link: hypograph variables of the MM surrogate `Gamma~_{k,h}` that the communication
//! and learning terms share. Per sensor k and step h:
//!
//! - `r* u >= ||p_h - a_k||`                    second-order cone `(r* u, x - a, y - b)`;
//! - `rho >= u^alpha`                           power cone `(rho, 1, u)` with exponent `1/alpha`;
//! - `g <= ln(k - rho)`, `k = 2 + 1/c`           exponential cone `(g, 1, k - rho)`;
//!
//! so that `Gamma~ = log2(c) + g / ln 2 <= log2(1 + c (2 - (r/r*)^alpha)) <= Gamma`. Every
//! relaxation is tight at the optimum because the objective wants `g` large.
//!
//! Each region cut of the step (`model::channel::RegionCut`) adds `z >= 0`,
//! `z >= offset - n . p_h` and subtracts `slope z` from `Gamma~`.

use crate::problem::builder::{Affine, ProgramBuilder};
use crate::problem::{Layout, Stage, Term};

/// Stamps the surrogate's cones and publishes `Gamma~` in `Layout::rate`.
#[derive(Debug, Clone, Copy, Default)]
pub struct LinkRate;

impl Term for LinkRate {
    fn name(&self) -> &'static str {
        "link_rate"
    }

    fn needs_surrogates(&self) -> bool {
        true
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        layout.rate = Vec::with_capacity(stage.sensors.len());
        for sensor in &stage.sensors {
            let a = stage.local(sensor.position);
            let mut gammas = Vec::with_capacity(stage.horizon);
            for h in 1..=stage.horizon {
                let sur = sensor.surrogates[h - 1];
                let (u, rho, g) = (program.var(), program.var(), program.var());
                program.second_order(&[
                    Affine::var(u, sur.r_star),
                    layout.state(h, 0).plus(-a.x),
                    layout.state(h, 1).plus(-a.y),
                ]);
                program.power(1.0 / sur.alpha, &Affine::var(rho, 1.0), &Affine::constant(1.0), &Affine::var(u, 1.0));
                program.exponential(
                    &Affine::var(g, 1.0),
                    &Affine::constant(1.0),
                    &Affine::var(rho, -1.0).plus(sur.k()),
                );
                let mut gamma = Affine::var(g, std::f64::consts::LOG2_E).plus(sur.c.log2());
                for cut in &sensor.cuts[h - 1] {
                    let z = program.var();
                    program.nonneg(&Affine::var(z, 1.0));
                    let offset = cut.offset - cut.normal.dot(&stage.origin);
                    let row = Affine::var(z, 1.0)
                        .plus(-offset)
                        .add_scaled(&layout.state(h, 0), cut.normal.x)
                        .add_scaled(&layout.state(h, 1), cut.normal.y);
                    program.nonneg(&row);
                    gamma.push(z, -cut.slope);
                }
                gammas.push(gamma);
            }
            layout.rate.push(gammas);
        }
    }
}
