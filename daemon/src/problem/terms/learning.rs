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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::{ConvexPolygon2, Vec2};
    use crate::model::kinematics::{ControlLimits, Kinematics};
    use crate::model::learning::LearningModel;
    use crate::problem::{Iterate, SafetySpec, SensorStage, TrustRegion};
    use clarabel::solver::{DefaultSettings, SolverStatus};

    const H: usize = 3;
    /// The paper's curves, and `B T0 / D_e = 1` sample per (bit/s/Hz x step) as on factory.
    const MODELS: [(f64, f64); 2] = [(1.718, 0.3781), (4.55, 0.7268)];

    fn stage(samples_before: f64) -> Stage {
        let models: Vec<LearningStage> =
            MODELS.iter().map(|&(a, b)| LearningStage { a, b, samples_before, samples_per_rate_step: 1.0 }).collect();
        let scale_inputs: Vec<(f64, f64, f64, f64)> = MODELS.iter().map(|&(a, b)| (a, b, 100.0, 1.0)).collect();
        let sensor = |model| SensorStage { position: Vec2::new(0.0, 0.0), model, surrogates: vec![], cuts: vec![] };
        Stage {
            horizon: H,
            dt: 0.2,
            origin: Vec2::new(0.0, 0.0),
            kinematics: Kinematics::Unicycle,
            limits: ControlLimits { min: [-1.0, -1.0], max: [1.0, 1.0], rate: [1.0, 1.0] },
            u_prev: [0.0, 0.0],
            iterate: Iterate { states: vec![[0.0; 3]; H + 1], controls: vec![[0.0; 2]; H] },
            reference: vec![[0.0; 3]; H],
            speeds: vec![0.0; H],
            trust: TrustRegion { position: 1.0, heading: 1.0 },
            footprint: ConvexPolygon2::rectangle(Vec2::new(0.0, 0.0), Vec2::new(0.6, 0.4), 0.0).unwrap(),
            obstacles: vec![],
            pairs: vec![],
            sensors: vec![sensor(0), sensor(1)],
            models,
            learning_scale: learning_scale(&scale_inputs, H),
            safety: SafetySpec { required: 0.0, d_max: 1.0, margin: 0.0, band_penalty: 0.0, slack_penalty: 0.0 },
        }
    }

    /// The optimal value of a program holding only the learning term, with every other variable
    /// fixed at 0 and the rates fixed at `rates[sensor][h - 1]`.
    fn program_value(stage: &Stage, term: &Learning, rates: &[Vec<f64>]) -> f64 {
        let mut program = ProgramBuilder::new();
        let mut layout = Layout::new(stage, &mut program);
        let fixed: Vec<_> = layout
            .states
            .iter()
            .flatten()
            .chain(layout.controls.iter().flatten())
            .chain(&layout.safety)
            .chain(&layout.slack)
            .chain(&layout.band)
            .copied()
            .collect();
        for v in fixed {
            program.zero(&Affine::var(v, 1.0));
        }
        layout.rate = rates.iter().map(|r| r.iter().map(|g| Affine::constant(*g)).collect()).collect();
        term.stamp(stage, &mut layout, &mut program);
        let tight =
            DefaultSettings { verbose: false, tol_gap_abs: 1e-12, tol_gap_rel: 1e-12, ..DefaultSettings::default() };
        let sol = program.solve(&tight).unwrap();
        assert_eq!(sol.status, SolverStatus::Solved);
        sol.objective
    }

    fn evaluation(rates: &[Vec<f64>]) -> Evaluation {
        Evaluation { states: vec![], controls: vec![], rates: rates.to_vec(), clearance: vec![], guarded: vec![] }
    }

    /// The cone form is exact, and its gradient with respect to one step's rate is the learning
    /// curve's slope `dPsi/dn` (model::learning) times the samples a unit of rate brings, over
    /// `E S2`: checked by central finite differences of the solved program, at the mission's
    /// start and with data already collected.
    #[test]
    fn the_programs_gradient_is_the_learning_curves_slope() {
        let term = Learning { weight: 2.0 };
        for samples_before in [100.0, 700.0] {
            let stage = stage(samples_before);
            let rates = vec![vec![8.0, 9.0, 10.0], vec![4.0, 3.0, 2.0]];
            let exact = term.weight * term.value(&stage, &evaluation(&rates)).unwrap();
            let solved = program_value(&stage, &term, &rates);
            assert!((solved - exact).abs() < 1e-6 * exact.abs(), "program {solved} vs closed form {exact}");
            for (k, &(a, b)) in MODELS.iter().enumerate() {
                let model = LearningModel {
                    name: String::new(),
                    a,
                    b,
                    historical_samples: samples_before,
                    bits_per_sample: 1.0,
                };
                let n = samples_before + rates[k].iter().sum::<f64>();
                let slope = term.weight * model.error_slope(n) / 2.0 / stage.learning_scale;
                let eps = 0.05;
                let mut up = rates.clone();
                up[k][1] += eps;
                let mut down = rates.clone();
                down[k][1] -= eps;
                let fd = (program_value(&stage, &term, &up) - program_value(&stage, &term, &down)) / (2.0 * eps);
                assert!(slope < 0.0, "more data, lower error");
                assert!((fd - slope).abs() < 1e-3 * slope.abs(), "model {k}, n0 {samples_before}: {fd} vs {slope}");
            }
        }
    }
}
