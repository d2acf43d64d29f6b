//! C2, learning: `(1/S2) sum_e (a_e / E) n_e^(-b_e)`, the models' classification error once the
//! horizon's data is in, with `n_e = N0_e + sum_{k in G_e} sum_h (B T0 / D_e) Gamma~_{k,h}` and
//! `N0_e = A_e + collected`.
//!
//! Cone form, scaled so that the cone sees numbers near 1: `nu_e = n_e / N0_e` and
//! `t_e >= nu_e^(-b_e)` as the power cone `(t_e, nu_e, 1)` with exponent `1/(1 + b_e)`; then
//! `n_e^(-b_e) = N0_e^(-b_e) t_e`. Because `Gamma~ <= Gamma` and the error falls with `n`,
//! the surrogate majorizes the true term, as MM requires.
//!
//! Normalisation `S2 = H mean_e[(a_e b_e / E) A_e^(-b_e - 1) B T0 / D_e]`: the mean gradient of
//! the raw term with respect to one `Gamma_{k,h}` at the mission's start (`n_e = A_e`), times H,
//! so that with alpha2 = alpha1 the learning term pulls on average as hard as the rate term when
//! the mission begins. S2 is fixed for the mission, so diminishing returns stay visible as data
//! is collected.

use crate::problem::builder::{Affine, ProgramBuilder};
use crate::problem::{CostSlot, Evaluation, Layout, LearningStage, Stage, Term};

/// The learning term.
#[derive(Debug, Clone, Copy)]
pub struct Learning {
    /// alpha2.
    pub weight: f64,
}

/// `S2` of the module documentation, from each model's `(a, b, A, B T0 / D)` and the horizon.
pub fn learning_scale(models: &[(f64, f64, f64, f64)], horizon: usize) -> f64 {
    if models.is_empty() {
        return 1.0;
    }
    let e = models.len() as f64;
    let mean: f64 = models.iter().map(|&(a, b, a0, per)| a * b / e * a0.powf(-b - 1.0) * per).sum::<f64>() / e;
    mean * horizon as f64
}

fn samples_after(stage: &Stage, model: usize, m: &LearningStage, rates: impl Fn(usize, usize) -> f64) -> f64 {
    let mut n = m.samples_before;
    for (k, sensor) in stage.sensors.iter().enumerate() {
        if sensor.model == model {
            n += (1..=stage.horizon).map(|h| m.samples_per_rate_step * rates(k, h)).sum::<f64>();
        }
    }
    n
}

impl Term for Learning {
    fn name(&self) -> &'static str {
        "learning"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        assert_eq!(layout.rate.len(), stage.sensors.len(), "the rate link must be stamped before the learning term");
        let e = stage.models.len() as f64;
        for (i, m) in stage.models.iter().enumerate() {
            let mut nu = Affine::constant(1.0);
            for (k, sensor) in stage.sensors.iter().enumerate() {
                if sensor.model == i {
                    for g in &layout.rate[k] {
                        nu = nu.add_scaled(g, m.samples_per_rate_step / m.samples_before);
                    }
                }
            }
            let t = program.var();
            program.power(1.0 / (1.0 + m.b), &Affine::var(t, 1.0), &nu, &Affine::constant(1.0));
            program.linear_cost(t, self.weight * m.a / e * m.samples_before.powf(-m.b) / stage.learning_scale);
        }
    }

    fn value(&self, stage: &Stage, eval: &Evaluation) -> Option<f64> {
        let e = stage.models.len() as f64;
        let total: f64 = stage
            .models
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let n = samples_after(stage, i, m, |k, h| eval.rates[k][h - 1]);
                m.a / e * n.powf(-m.b)
            })
            .sum();
        Some(total / stage.learning_scale)
    }

    fn weight(&self) -> f64 {
        self.weight
    }
    fn slot(&self) -> CostSlot {
        CostSlot::Learning
    }
}
