//! Learning curves of the edge models and the ledger of collected data.
//!
//! Classification error of model e after `n` samples: `Psi_e(n) = a_e n^(-b_e)`.
//! Samples available to model e: `n_e = A_e + (collected so far) + (collected in the horizon)`,
//! where a sensor of model e sending at `Gamma` bit/s/Hz for one step adds `B T0 Gamma / D_e`.

use super::channel::{LinkBudget, Sensor};
use super::geometry::Vec2;

/// One edge model's empirical learning curve and data format.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct LearningModel {
    /// A name for reports (`cnn`, `svm`, ...).
    pub name: String,
    /// Scale `a_e` of the error curve.
    pub a: f64,
    /// Decay exponent `b_e` of the error curve (`b_e > 0`).
    pub b: f64,
    /// Historical samples `A_e` the model was trained on before the mission.
    pub historical_samples: f64,
    /// Bits per sample `D_e`.
    pub bits_per_sample: f64,
}

impl LearningModel {
    /// `Psi(n) = a n^(-b)`.
    pub fn error(&self, samples: f64) -> f64 {
        self.a * samples.powf(-self.b)
    }

    /// `dPsi/dn = -a b n^(-b-1)`.
    pub fn error_slope(&self, samples: f64) -> f64 {
        -self.a * self.b * samples.powf(-self.b - 1.0)
    }
}

/// Data collected on this mission, per sensor and per model.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct DataLedger {
    /// Bits received from each sensor.
    pub bits_per_sensor: Vec<f64>,
    /// Samples collected for each model (`bits / D_e`, summed over its sensors).
    pub samples_per_model: Vec<f64>,
}

impl DataLedger {
    /// An empty ledger for `sensors` sensors and `models` models.
    pub fn new(sensors: usize, models: usize) -> Self {
        Self { bits_per_sensor: vec![0.0; sensors], samples_per_model: vec![0.0; models] }
    }

    /// Credits `bits` received from `sensor`, which feeds `model`.
    pub fn credit(&mut self, sensor: usize, model: &LearningModel, model_index: usize, bits: f64) {
        self.bits_per_sensor[sensor] += bits;
        self.samples_per_model[model_index] += bits / model.bits_per_sample;
    }
}

/// Credits one step of driving from `from` to `to` (positions) lasting `dt` seconds: sensor k
/// delivers `B dt (Gamma_k(from) + Gamma_k(to)) / 2` bits (trapezoid rule on the channel it is
/// given; the planner's own model uses the end-of-step rate).
pub fn credit_step(
    ledger: &mut DataLedger,
    sensors: &[Sensor],
    models: &[LearningModel],
    link: &LinkBudget,
    from: Vec2,
    to: Vec2,
    dt: f64,
) {
    for (k, s) in sensors.iter().enumerate() {
        let gamma = 0.5 * (s.rate(from, link) + s.rate(to, link));
        ledger.credit(k, &models[s.model], s.model, link.bandwidth_hz * dt * gamma);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_curves() {
        let cnn =
            LearningModel { name: "cnn".into(), a: 1.718, b: 0.3781, historical_samples: 100.0, bits_per_sample: 1e4 };
        assert!((cnn.error(100.0) - 1.718 * 100f64.powf(-0.3781)).abs() < 1e-12);
        let h = 1e-4;
        let fd = (cnn.error(500.0 + h) - cnn.error(500.0 - h)) / (2.0 * h);
        assert!((fd - cnn.error_slope(500.0)).abs() < 1e-9);
        let mut ledger = DataLedger::new(1, 1);
        ledger.credit(0, &cnn, 0, 2e4);
        assert_eq!(ledger.samples_per_model[0], 2.0);
    }
}
