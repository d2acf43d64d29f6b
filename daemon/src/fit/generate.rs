//! Synthetic received-power measurements with log-normal shadowing, to test and demonstrate
//! the channel fit without a radio.
//!
//! Sample `i` is heard from sensor `i mod K` (the sensors take turns), at a position drawn
//! uniformly on the floor, redrawn while it falls inside an obstacle or closer than
//! [`MIN_RANGE_M`] to that sensor. Its received power is the truth scenario's own channel
//! ([`Sensor::snr`], regions included) plus Gaussian noise in dB:
//! `rx_dbm = 10 log10(SNR(z) sigma^2) + 30 + noise_db w`, `w ~ N(0, 1)`, which is log-normal
//! shadowing of standard deviation `noise_db` dB. Normal deviates come from the Box-Muller
//! transform `w = sqrt(-2 ln u1) cos(2 pi u2)` of two uniforms `u1 in (0, 1]`, `u2 in [0, 1)`
//! from a xoshiro256++ generator seeded with `seed`, so a seed gives the same file every time.
//! Every sample draws the same number of variates whatever `noise_db` is: with one seed, the
//! positions are identical across noise levels and the noise scales linearly.

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use thiserror::Error;

use super::regions::Floor;
use super::samples::ChannelSample;
use crate::model::channel::Sensor;
use crate::model::geometry::Vec2;
use crate::scenario::Scenario;

/// Smallest distance from a sample to its sensor, metres.
pub const MIN_RANGE_M: f64 = 0.5;
/// Position draws allowed per sample before the floor is declared too cluttered.
const MAX_DRAWS_PER_SAMPLE: usize = 1000;

/// What to generate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenerateOptions {
    /// Number of samples (all sensors together).
    pub n: usize,
    /// Standard deviation of the shadowing, dB (>= 0).
    pub noise_db: f64,
    /// Seed of the generator.
    pub seed: u64,
    /// Where positions are drawn.
    pub floor: Floor,
}

/// Why samples cannot be generated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GenerateError {
    /// `n` is 0.
    #[error("the number of samples must be at least 1")]
    NoSamples,
    /// Negative or non-finite noise.
    #[error("noise must be a finite number of dB >= 0, got {0}")]
    BadNoise(f64),
    /// The truth has no sensors.
    #[error("the truth scenario has no sensors")]
    NoSensors,
    /// A truth sensor that the target scenario does not have at the same position.
    #[error("truth sensor \"{0}\" is not in the scenario at the same position")]
    SensorMismatch(String),
    /// No free position found.
    #[error("no position on the floor outside the obstacles and {MIN_RANGE_M} m from sensor \"{0}\"")]
    NoFreePosition(String),
}

/// Checks that every sensor of `truth` is in `target` under the same name and position, so
/// that samples generated from the truth can be fitted against the target.
pub fn check_sensors_match(truth: &[Sensor], target: &[Sensor]) -> Result<(), GenerateError> {
    for t in truth {
        let same = target.iter().any(|s| s.name == t.name && (s.position - t.position).norm() < 1e-9);
        if !same {
            return Err(GenerateError::SensorMismatch(t.name.clone()));
        }
    }
    Ok(())
}

/// A standard normal deviate by Box-Muller.
fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Generates `opts.n` samples from the channel of `truth` (see the module's documentation).
/// Sample `line`s are 0; sensor indices are the truth's.
pub fn generate_samples(truth: &Scenario, opts: &GenerateOptions) -> Result<Vec<ChannelSample>, GenerateError> {
    if opts.n == 0 {
        return Err(GenerateError::NoSamples);
    }
    if !opts.noise_db.is_finite() || opts.noise_db < 0.0 {
        return Err(GenerateError::BadNoise(opts.noise_db));
    }
    let sensors = &truth.mission.sensors;
    if sensors.is_empty() {
        return Err(GenerateError::NoSensors);
    }
    let link = &truth.mission.link;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(opts.seed);
    let size = opts.floor.size();
    let mut out = Vec::with_capacity(opts.n);
    for i in 0..opts.n {
        let k = i % sensors.len();
        let s = &sensors[k];
        let mut position = None;
        for _ in 0..MAX_DRAWS_PER_SAMPLE {
            let z = opts.floor.min + Vec2::new(rng.random::<f64>() * size.x, rng.random::<f64>() * size.y);
            if (z - s.position).norm() >= MIN_RANGE_M && !truth.obstacles.iter().any(|o| o.contains(z)) {
                position = Some(z);
                break;
            }
        }
        let position = position.ok_or_else(|| GenerateError::NoFreePosition(s.name.clone()))?;
        let rx_w = s.snr(position, link) * link.noise_w;
        let rx_dbm = 10.0 * rx_w.log10() + 30.0 + opts.noise_db * normal(&mut rng);
        out.push(ChannelSample { line: 0, position, sensor: k, rx_dbm });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_noise_free_and_consistent_with_the_rate() {
        let sc = Scenario::load("factory").unwrap();
        let floor = Floor::of_scenario(&sc);
        let opts = GenerateOptions { n: 200, noise_db: 0.0, seed: 5, floor };
        let a = generate_samples(&sc, &opts).unwrap();
        assert_eq!(a, generate_samples(&sc, &opts).unwrap());
        let noisy = generate_samples(&sc, &GenerateOptions { noise_db: 3.0, ..opts }).unwrap();
        let link = sc.mission.link;
        for (s, n) in a.iter().zip(&noisy) {
            assert_eq!(s.position, n.position, "positions do not depend on the noise");
            assert!(floor.contains(s.position) && !sc.obstacles.iter().any(|o| o.contains(s.position)));
            let sensor = &sc.mission.sensors[s.sensor];
            // rx_dbm - noise_dbm is the SNR in dB that the planner's rate uses.
            let snr_db = s.rx_dbm - (10.0 * link.noise_w.log10() + 30.0);
            assert!((snr_db - 10.0 * sensor.snr(s.position, &link).log10()).abs() < 1e-9);
        }
        let d: Vec<f64> = a.iter().zip(&noisy).map(|(s, n)| n.rx_dbm - s.rx_dbm).collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
        assert!(mean.abs() < 0.6 && (sd - 3.0).abs() < 0.45, "noise mean {mean}, sd {sd}");
        assert_eq!(generate_samples(&sc, &GenerateOptions { n: 0, ..opts }), Err(GenerateError::NoSamples));
        assert!(generate_samples(&sc, &GenerateOptions { noise_db: -1.0, ..opts }).is_err());
    }
}
