//! Crediting received data along a driven path.
//!
//! Over one step from `s_h` to `s_{h+1}` sensor k delivers `B T0 (Gamma_k(s_h) + Gamma_k(s_{h+1})) / 2`
//! bits (trapezoid rule on the true channel; the planner's model uses the end-of-step rate).

use crate::model::channel::{LinkBudget, Sensor};
use crate::model::geometry::Vec2;
use crate::model::learning::{DataLedger, LearningModel};

/// Credits one step of driving from `from` to `to` (positions) lasting `dt` seconds.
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
