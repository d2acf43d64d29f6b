//! The `learning` section of a comparison's `summary.md`: what each scheme's data bought each
//! edge model. Per scheme and model: the samples collected, the classification error before
//! (`Psi_e(A_e)`) and after (`Psi_e(A_e + n_e)`) the mission, and the error reduction per Mbit of
//! that model's data (`n_e D_e` bits), so that a reader sees which model a scheme's route
//! favoured and what it was worth (docs/learning.md has the analysis).

use std::fmt::Write as _;

use super::summary::RunSummary;
use crate::model::learning::LearningModel;

/// What one run's data did for one model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ModelGain {
    /// Samples collected on the mission.
    pub samples: f64,
    /// `Psi_e(A_e)`.
    pub error_before: f64,
    /// `Psi_e(A_e + samples)`.
    pub error_after: f64,
    /// `(error_before - error_after)` per Mbit of the model's data; NaN without data.
    pub reduction_per_mbit: f64,
}

impl ModelGain {
    /// The gain of `samples` collected for `model`.
    pub fn of(model: &LearningModel, samples: f64) -> Self {
        let error_before = model.error(model.historical_samples);
        let error_after = model.error(model.historical_samples + samples);
        let mbit = samples * model.bits_per_sample / 1e6;
        let reduction_per_mbit = if mbit > 0.0 { (error_before - error_after) / mbit } else { f64::NAN };
        Self { samples, error_before, error_after, reduction_per_mbit }
    }
}

/// The section's Markdown: one table row per scheme and model.
pub(crate) fn learning_markdown(models: &[LearningModel], runs: &[&RunSummary]) -> String {
    if models.is_empty() {
        return String::new();
    }
    let mut md = String::from("\n## Learning: what the data bought\n\n");
    md += "| scheme | model | samples | error before | error after | reduction | reduction per Mbit |\n";
    md += "|---|---|---|---|---|---|---|\n";
    for run in runs {
        for model in models {
            let samples = run.samples.get(&model.name).copied().unwrap_or(0.0);
            let g = ModelGain::of(model, samples);
            let _ = writeln!(
                md,
                "| {} | {} | {:.0} | {:.5} | {:.5} | {:.2} % | {:.3e} |",
                run.scheme,
                model.name,
                g.samples,
                g.error_before,
                g.error_after,
                100.0 * (g.error_before - g.error_after) / g.error_before,
                g.reduction_per_mbit
            );
        }
    }
    md += "\nerror = Psi_e(A_e + samples); a model's data is its samples times D_e bits. ";
    md += "Diminishing returns: the reduction per Mbit falls as a run collects more.\n";
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cnn() -> LearningModel {
        LearningModel { name: "cnn".into(), a: 1.718, b: 0.3781, historical_samples: 100.0, bits_per_sample: 2e4 }
    }

    #[test]
    fn the_gain_follows_the_learning_curve() {
        let g = ModelGain::of(&cnn(), 1900.0);
        // Psi(100) = 1.718 * 100^-0.3781 and Psi(2000) = 1.718 * 2000^-0.3781.
        assert!((g.error_before - 1.718 * 100f64.powf(-0.3781)).abs() < 1e-12);
        assert!((g.error_after - 1.718 * 2000f64.powf(-0.3781)).abs() < 1e-12);
        assert!((g.reduction_per_mbit - (g.error_before - g.error_after) / 38.0).abs() < 1e-12);
        assert!(ModelGain::of(&cnn(), 0.0).reduction_per_mbit.is_nan());
        // Diminishing returns: twice the data buys less than twice the reduction.
        let half = ModelGain::of(&cnn(), 950.0);
        assert!(half.reduction_per_mbit > g.reduction_per_mbit);
    }
}
