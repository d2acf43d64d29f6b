//! Learning-curve fits `Psi(n) = a n^(-b)` from (samples, error) points.
//!
//! Stage 1, log-log least squares: `ln Psi = ln a - b ln n` is a line in `ln n`, so
//! `b = -S_xy / S_xx`, `ln a = mean(ln Psi) + b mean(ln n)` with `x = ln n`, `y = ln Psi`.
//! It weighs relative errors equally, which over-weighs the small errors at large `n`.
//!
//! Stage 2, the refinement: Levenberg-Marquardt on the squared error in linear space,
//! `S(a, b) = sum_i (a n_i^(-b) - Psi_i)^2`, started at stage 1. With residuals
//! `r_i = a n_i^(-b) - Psi_i` and Jacobian rows `J_i = (n_i^(-b), -a n_i^(-b) ln n_i)`, each step
//! solves `(J^T J + lambda diag(J^T J)) delta = -J^T r`; a step that lowers `S` (and keeps
//! `a > 0`) is taken and `lambda` divided by 3, otherwise `lambda` is multiplied by 4. It stops
//! when the step is below `1e-12` relative to `(a, b)`, when `S` stops decreasing, or after
//! [`MAX_ITERATIONS`]. `S` never increases, so the refinement is at least as good as stage 1 in
//! the squared error.

use std::fmt;

use super::samples::LearningResult;

/// Cap on Levenberg-Marquardt iterations.
pub const MAX_ITERATIONS: usize = 200;
/// Below this many points a model's fit is reported with a warning (2 points fit exactly).
pub const MIN_POINTS: usize = 3;

/// A fitted learning curve and its quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerLawFit {
    /// `(a, b)` of the log-log least squares (stage 1).
    pub log_log: (f64, f64),
    /// Refined scale `a`.
    pub a: f64,
    /// Refined exponent `b`.
    pub b: f64,
    /// Points used.
    pub n: usize,
    /// Levenberg-Marquardt iterations taken.
    pub iterations: usize,
    /// RMS of `a n^-b - Psi` after stage 1.
    pub log_log_rms: f64,
    /// RMS of `a n^-b - Psi` after the refinement.
    pub rms: f64,
    /// `1 - SS_res / SS_tot` of the refined curve, in linear space.
    pub r_squared: f64,
}

impl PowerLawFit {
    /// `a n^-b`.
    pub fn error(&self, n: f64) -> f64 {
        self.a * n.powf(-self.b)
    }
}

fn squared_error(points: &[(f64, f64)], a: f64, b: f64) -> f64 {
    points.iter().map(|(n, e)| (a * n.powf(-b) - e).powi(2)).sum()
}

/// Fits `Psi = a n^-b` to `(n, Psi)` points (both positive); `None` with fewer than 2 points or
/// when all `n` are equal.
pub fn fit_power_law(points: &[(f64, f64)]) -> Option<PowerLawFit> {
    let m = points.len();
    if m < 2 {
        return None;
    }
    let mf = m as f64;
    let mx = points.iter().map(|p| p.0.ln()).sum::<f64>() / mf;
    let my = points.iter().map(|p| p.1.ln()).sum::<f64>() / mf;
    let sxx: f64 = points.iter().map(|p| (p.0.ln() - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0.ln() - mx) * (p.1.ln() - my)).sum();
    if sxx <= 1e-12 * mf {
        return None;
    }
    let b0 = -sxy / sxx;
    let a0 = (my + b0 * mx).exp();
    let (mut a, mut b) = (a0, b0);
    let mut s = squared_error(points, a, b);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    while iterations < MAX_ITERATIONS && s > 0.0 {
        iterations += 1;
        let (mut jaa, mut jab, mut jbb, mut ga, mut gb) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (n, e) in points {
            let p = n.powf(-b);
            let (da, db) = (p, -a * p * n.ln());
            let r = a * p - e;
            jaa += da * da;
            jab += da * db;
            jbb += db * db;
            ga += da * r;
            gb += db * r;
        }
        let mut improved = false;
        while lambda < 1e12 {
            let (haa, hbb) = (jaa * (1.0 + lambda), jbb * (1.0 + lambda));
            let det = haa * hbb - jab * jab;
            if det.is_finite() && det > 0.0 {
                let da = (-ga * hbb + gb * jab) / det;
                let db = (-gb * haa + ga * jab) / det;
                let (na, nb) = (a + da, b + db);
                let ns = if na > 0.0 { squared_error(points, na, nb) } else { f64::INFINITY };
                if ns < s {
                    let small = da.abs() <= 1e-12 * a.abs().max(1e-300) && db.abs() <= 1e-12 * b.abs().max(1.0);
                    (a, b, s) = (na, nb, ns);
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = !small;
                    break;
                }
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    let mean_e = points.iter().map(|p| p.1).sum::<f64>() / mf;
    let ss_tot: f64 = points.iter().map(|p| (p.1 - mean_e).powi(2)).sum();
    Some(PowerLawFit {
        log_log: (a0, b0),
        a,
        b,
        n: m,
        iterations,
        log_log_rms: (squared_error(points, a0, b0) / mf).sqrt(),
        rms: (s / mf).sqrt(),
        r_squared: if ss_tot > 0.0 { 1.0 - s / ss_tot } else { 1.0 },
    })
}

/// Something the user should know about one model's fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CurveWarning {
    /// Fewer than [`MIN_POINTS`] points.
    TooFewPoints(usize),
    /// No fit possible (fewer than 2 points or a single sample count): not written.
    Unfittable,
    /// The error does not decrease with the samples (`b <= 0`): not written.
    NotDecreasing(f64),
}

impl fmt::Display for CurveWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewPoints(n) => write!(f, "only {n} points (at least {MIN_POINTS} wanted)"),
            Self::Unfittable => write!(f, "too few points or sample counts to fit; not written"),
            Self::NotDecreasing(b) => write!(f, "exponent b = {b:.4} <= 0: the error does not fall; not written"),
        }
    }
}

/// The fit of one model's learning curve.
#[derive(Debug, Clone)]
pub struct ModelFit {
    /// The model's name.
    pub model: String,
    /// Points given.
    pub n: usize,
    /// The curve, when one could be fitted.
    pub fit: Option<PowerLawFit>,
    /// Warnings.
    pub warnings: Vec<CurveWarning>,
}

impl ModelFit {
    /// `(a, b)` if they may be written into a scenario (a fit with `a, b > 0`).
    pub fn writable(&self) -> Option<(f64, f64)> {
        self.fit.filter(|f| f.a > 0.0 && f.b > 0.0).map(|f| (f.a, f.b))
    }
}

/// Fits every model in `results`, in order of first appearance.
pub fn fit_learning(results: &[LearningResult]) -> Vec<ModelFit> {
    let mut names: Vec<&str> = Vec::new();
    for r in results {
        if !names.contains(&r.model.as_str()) {
            names.push(&r.model);
        }
    }
    names
        .into_iter()
        .map(|name| {
            let points: Vec<(f64, f64)> =
                results.iter().filter(|r| r.model == name).map(|r| (r.samples, r.error)).collect();
            let fit = fit_power_law(&points);
            let mut warnings = Vec::new();
            if points.len() < MIN_POINTS {
                warnings.push(CurveWarning::TooFewPoints(points.len()));
            }
            match fit {
                None => warnings.push(CurveWarning::Unfittable),
                Some(f) if f.b <= 0.0 => warnings.push(CurveWarning::NotDecreasing(f.b)),
                Some(_) => {}
            }
            ModelFit { model: name.to_string(), n: points.len(), fit, warnings }
        })
        .collect()
}

/// The fits as a table, one row per model: points, the log-log start `(a, b)` and its RMS error,
/// the refined `(a, b)`, its RMS error and `R^2`; then the warnings.
pub fn format_report(fits: &[ModelFit]) -> String {
    let mut out = format!(
        "{:<10} {:>4} {:>9} {:>8} {:>10} {:>9} {:>8} {:>10} {:>7}\n",
        "model", "n", "a_loglog", "b_loglog", "rms_loglog", "a", "b", "rms", "R^2"
    );
    for m in fits {
        match m.fit {
            Some(f) => out.push_str(&format!(
                "{:<10} {:>4} {:>9.4} {:>8.4} {:>10.3e} {:>9.4} {:>8.4} {:>10.3e} {:>7.4}\n",
                m.model, m.n, f.log_log.0, f.log_log.1, f.log_log_rms, f.a, f.b, f.rms, f.r_squared
            )),
            None => out.push_str(&format!("{:<10} {:>4}   (no fit)\n", m.model, m.n)),
        }
    }
    for m in fits {
        for w in &m.warnings {
            out.push_str(&format!("warning: {}: {w}\n", m.model));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::Xoshiro256PlusPlus;
    use rand::{RngExt, SeedableRng};

    /// 30 sample counts log-spaced over [100, 20000] on `a n^-b`, each error multiplied by
    /// `1 + noise u`, `u` uniform in [-1, 1].
    fn noisy_curve(a: f64, b: f64, noise: f64, seed: u64) -> Vec<(f64, f64)> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        (0..30)
            .map(|i| {
                let n = 100.0 * 200f64.powf(i as f64 / 29.0);
                (n, a * n.powf(-b) * (1.0 + noise * (2.0 * rng.random::<f64>() - 1.0)))
            })
            .collect()
    }

    #[test]
    fn exact_on_a_noise_free_curve() {
        let f = fit_power_law(&noisy_curve(1.718, 0.3781, 0.0, 1)).unwrap();
        assert!((f.a - 1.718).abs() < 1e-9 && (f.b - 0.3781).abs() < 1e-9, "{f:?}");
        assert!(f.rms < 1e-12 && (f.r_squared - 1.0).abs() < 1e-12);
    }

    /// The paper's curves, CNN (1.718, 0.3781) and SVM (4.55, 0.7268), from 30 points with 5 %
    /// multiplicative noise, five seeds each: a within 10 % and b within 0.02 (measured worst: 8.6 %
    /// and 0.015, SVM seed 1: a and b trade off along the curve); the refinement never
    /// has a larger squared error than the log-log start, and ends at a local minimum of `S`.
    #[test]
    fn recovers_the_papers_curves_from_noisy_points() {
        for (a, b) in [(1.718, 0.3781), (4.55, 0.7268)] {
            for seed in 0..5 {
                let pts = noisy_curve(a, b, 0.05, seed);
                let f = fit_power_law(&pts).unwrap();
                assert!((f.a / a - 1.0).abs() < 0.10 && (f.b - b).abs() < 0.02, "({a}, {b}) seed {seed}: {f:?}");
                assert!(f.rms <= f.log_log_rms + 1e-15, "{f:?}");
                let at = squared_error(&pts, f.a, f.b);
                for (da, db) in [(1e-4 * f.a, 0.0), (-1e-4 * f.a, 0.0), (0.0, 1e-4), (0.0, -1e-4)] {
                    assert!(squared_error(&pts, f.a + da, f.b + db) > at, "not a local minimum: {f:?}");
                }
            }
        }
    }

    #[test]
    fn groups_by_model_and_warns() {
        let mut results: Vec<LearningResult> = noisy_curve(1.718, 0.3781, 0.0, 0)
            .into_iter()
            .enumerate()
            .map(|(i, (n, e))| LearningResult { line: i + 2, model: "cnn".into(), samples: n, error: e })
            .collect();
        results.push(LearningResult { line: 40, model: "svm".into(), samples: 100.0, error: 0.1 });
        results.push(LearningResult { line: 41, model: "rising".into(), samples: 100.0, error: 0.1 });
        results.push(LearningResult { line: 42, model: "rising".into(), samples: 200.0, error: 0.2 });
        let fits = fit_learning(&results);
        assert_eq!(fits.iter().map(|f| f.model.as_str()).collect::<Vec<_>>(), ["cnn", "svm", "rising"]);
        assert!(fits[0].warnings.is_empty() && fits[0].writable().is_some());
        assert_eq!(fits[1].warnings, [CurveWarning::TooFewPoints(1), CurveWarning::Unfittable]);
        assert!(matches!(fits[2].warnings[1], CurveWarning::NotDecreasing(b) if b < 0.0));
        assert!(fits[2].writable().is_none());
    }
}
