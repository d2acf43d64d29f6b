//! Path-loss fits per sensor and region from received-power samples.
//!
//! The channel model is that of [`Sensor::snr`]: the received signal power (after combining
//! over the `N` server antennas) is `P_rx = N beta r^(-alpha) p`, so that `P_rx / sigma^2` is the
//! SNR. A sample's linear path gain is therefore `G = P_rx / (p N)`, with `P_rx` and `p` in
//! watts, and in decibels `G_dB = rx_dbm - 30 - 10 log10(p) - 10 log10(N)`.
//!
//! Taking `10 log10` of `G = beta r^(-alpha)` gives the straight line
//! `G_dB = beta_dB - alpha x` in `x = 10 log10 r`, the issue's `log10 G = log10 beta - alpha log10 r`
//! scaled by 10 so that residuals read in dB. Ordinary least squares over the `n` samples of one
//! group: `alpha = -S_xy / S_xx`, `beta_dB = mean(G_dB) + alpha mean(x)`, with
//! `S_xx = sum (x - mean x)^2` and `S_xy = sum (x - mean x)(G_dB - mean G_dB)`. Fit quality:
//! `R^2 = 1 - SS_res / SS_tot`, RMS residual `sqrt(SS_res / n)` dB (an estimate of the shadowing's
//! standard deviation), and the standard errors `se(alpha) = s / sqrt(S_xx)`,
//! `se(beta_dB) = s sqrt(1/n + mean(x)^2 / S_xx)` with `s^2 = SS_res / (n - 2)`.
//!
//! Groups: every region the scenario gives a sensor is fitted on its own (a sample belongs to
//! the first region containing it, as in [`Sensor::loss_at`]), and the samples in no region fit
//! the sensor's default (`loss`) path loss. A sensor without regions gets them derived from the
//! obstacles ([`super::regions`]): all its shadows are then fitted together as one NLoS group,
//! since they are one physical situation and pooling lets small shadows share samples.

use std::fmt;

use super::regions::{derive_regions, Floor, ShadowError};
use super::samples::ChannelSample;
use crate::model::channel::{db_to_linear, LinkBudget, PathLoss, Region, Sensor};
use crate::model::geometry::point_in_simple_polygon;
use crate::scenario::Scenario;

/// Below this many samples a group's fit is reported with a warning and not written into a
/// scenario. With shadowing of 4 to 8 dB and ranges spanning one decade, 10 samples give a
/// standard error on alpha of roughly 0.2 to 0.4, about the gap between LoS and NLoS exponents.
pub const MIN_SAMPLES: usize = 10;
/// Exponents outside this range are physically unusual for indoor links and get a warning.
pub const PLAUSIBLE_ALPHA: (f64, f64) = (1.5, 6.0);
/// Exponents the scenario format accepts; a fit outside is never written.
pub const SCENARIO_ALPHA: (f64, f64) = (1.0, 10.0);

/// Which samples a fit uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitGroup {
    /// Samples in no region: the sensor's default (LoS) path loss.
    Default,
    /// Samples in the scenario's region with this index.
    Region(usize),
    /// Samples in any of the regions derived from the obstacles (pooled NLoS).
    Shadows,
}

/// The regions a sensor's samples are sorted into.
#[derive(Debug, Clone)]
pub struct SensorLayout {
    /// The scenario's regions, or derived shadows when it gives none.
    pub regions: Vec<Region>,
    /// Whether `regions` were derived from the obstacles.
    pub derived: bool,
}

impl SensorLayout {
    /// The scenario's regions of `sensor`, or, when it has none, the shadows of the obstacles
    /// on `floor` (carrying the sensor's default loss until fitted).
    pub fn of(sensor: &Sensor, sc: &Scenario, floor: &Floor) -> Result<Self, ShadowError> {
        if sensor.regions.is_empty() {
            let regions =
                derive_regions(sensor.position, &sc.obstacles, &sc.obstacle_names, floor, sensor.default_loss)?;
            Ok(Self { regions, derived: true })
        } else {
            Ok(Self { regions: sensor.regions.clone(), derived: false })
        }
    }

    /// The group of a sample at `z`.
    fn group_of(&self, z: crate::model::geometry::Vec2) -> FitGroup {
        match self.regions.iter().position(|r| point_in_simple_polygon(&r.vertices, z)) {
            None => FitGroup::Default,
            Some(_) if self.derived => FitGroup::Shadows,
            Some(j) => FitGroup::Region(j),
        }
    }

    /// The groups this layout has, default first.
    pub fn groups(&self) -> Vec<FitGroup> {
        let mut g = vec![FitGroup::Default];
        if self.derived {
            if !self.regions.is_empty() {
                g.push(FitGroup::Shadows);
            }
        } else {
            g.extend((0..self.regions.len()).map(FitGroup::Region));
        }
        g
    }

    /// A name for reports.
    fn group_name(&self, g: FitGroup) -> String {
        match g {
            FitGroup::Default => "default (loss)".into(),
            FitGroup::Region(j) => self.regions[j].name.clone(),
            FitGroup::Shadows => format!("nlos ({} derived shadows)", self.regions.len()),
        }
    }
}

/// A least-squares line `G_dB = beta_dB - alpha 10 log10 r` and its quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// Fitted gain at 1 m, dB.
    pub beta_db: f64,
    /// Fitted exponent.
    pub alpha: f64,
    /// Samples used.
    pub n: usize,
    /// Coefficient of determination `1 - SS_res / SS_tot` (1 when both are 0).
    pub r_squared: f64,
    /// RMS residual, dB.
    pub rms_db: f64,
    /// Standard error of `beta_db` (NaN with fewer than 3 samples).
    pub beta_db_se: f64,
    /// Standard error of `alpha` (NaN with fewer than 3 samples).
    pub alpha_se: f64,
}

/// Least squares of `y = beta_db - alpha x` on points `(x, y)`; `None` with fewer than 2 points
/// or when the `x` values do not spread (`S_xx <= 1e-12 n`).
pub fn fit_line(points: &[(f64, f64)]) -> Option<LineFit> {
    let n = points.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = points.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = points.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 1e-12 * nf {
        return None;
    }
    let alpha = -sxy / sxx;
    let beta_db = my + alpha * mx;
    let ss_res: f64 = points.iter().map(|p| (p.1 - (beta_db - alpha * p.0)).powi(2)).sum();
    let r_squared = if syy > 0.0 { 1.0 - ss_res / syy } else { 1.0 };
    let s2 = if n > 2 { ss_res / (nf - 2.0) } else { f64::NAN };
    Some(LineFit {
        beta_db,
        alpha,
        n,
        r_squared,
        rms_db: (ss_res / nf).sqrt(),
        beta_db_se: (s2 * (1.0 / nf + mx * mx / sxx)).sqrt(),
        alpha_se: (s2 / sxx).sqrt(),
    })
}

/// Something the user should know about one group's fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FitWarning {
    /// Fewer than [`MIN_SAMPLES`] samples: not written.
    TooFewSamples(usize),
    /// No fit possible (fewer than 2 samples, or all at one range): not written.
    Unfittable,
    /// The exponent is outside [`PLAUSIBLE_ALPHA`].
    ImplausibleExponent(f64),
    /// The exponent is outside what the scenario accepts ([`SCENARIO_ALPHA`]): not written.
    ExponentOutOfDomain(f64),
}

impl fmt::Display for FitWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewSamples(n) => write!(f, "only {n} samples (at least {MIN_SAMPLES} wanted); not written"),
            Self::Unfittable => write!(f, "too few samples or ranges to fit a line; not written"),
            Self::ImplausibleExponent(a) => {
                write!(f, "exponent {a:.3} outside [{}, {}]", PLAUSIBLE_ALPHA.0, PLAUSIBLE_ALPHA.1)
            }
            Self::ExponentOutOfDomain(a) => write!(
                f,
                "exponent {a:.3} outside the scenario's [{}, {}]; not written",
                SCENARIO_ALPHA.0, SCENARIO_ALPHA.1
            ),
        }
    }
}

/// The fit of one sensor's group.
#[derive(Debug, Clone)]
pub struct GroupFit {
    /// Sensor index.
    pub sensor: usize,
    /// Which samples.
    pub group: FitGroup,
    /// Group name for reports.
    pub name: String,
    /// Samples in the group.
    pub n: usize,
    /// The line, when one could be fitted.
    pub fit: Option<LineFit>,
    /// Warnings.
    pub warnings: Vec<FitWarning>,
}

impl GroupFit {
    /// The fitted path loss if it may be written into a scenario (enough samples, exponent in
    /// the scenario's domain).
    pub fn writable(&self) -> Option<PathLoss> {
        let f = self.fit?;
        let ok = self.n >= MIN_SAMPLES && (SCENARIO_ALPHA.0..=SCENARIO_ALPHA.1).contains(&f.alpha);
        ok.then(|| PathLoss { beta: db_to_linear(f.beta_db), alpha: f.alpha })
    }
}

/// `(10 log10 r, G_dB)` of a sample heard from `sensor`: the regression's point.
fn regression_point(sample: &ChannelSample, sensor: &Sensor, link: &LinkBudget) -> (f64, f64) {
    let r = (sample.position - sensor.position).norm();
    let gain_db = sample.rx_dbm - 30.0 - 10.0 * (sensor.power_w * link.array_gain).log10();
    (10.0 * r.log10(), gain_db)
}

/// Fits every group of every sensor; `layouts[k]` sorts sensor k's samples.
pub fn fit_channel(
    samples: &[ChannelSample],
    sensors: &[Sensor],
    layouts: &[SensorLayout],
    link: &LinkBudget,
) -> Vec<GroupFit> {
    let mut out = Vec::new();
    for (k, (sensor, layout)) in sensors.iter().zip(layouts).enumerate() {
        for group in layout.groups() {
            let points: Vec<(f64, f64)> = samples
                .iter()
                .filter(|s| s.sensor == k && layout.group_of(s.position) == group)
                .map(|s| regression_point(s, sensor, link))
                .collect();
            let fit = fit_line(&points);
            let mut warnings = Vec::new();
            match fit {
                None => warnings.push(FitWarning::Unfittable),
                Some(f) => {
                    if f.n < MIN_SAMPLES {
                        warnings.push(FitWarning::TooFewSamples(f.n));
                    }
                    if !(SCENARIO_ALPHA.0..=SCENARIO_ALPHA.1).contains(&f.alpha) {
                        warnings.push(FitWarning::ExponentOutOfDomain(f.alpha));
                    } else if !(PLAUSIBLE_ALPHA.0..=PLAUSIBLE_ALPHA.1).contains(&f.alpha) {
                        warnings.push(FitWarning::ImplausibleExponent(f.alpha));
                    }
                }
            }
            out.push(GroupFit { sensor: k, group, name: layout.group_name(group), n: points.len(), fit, warnings });
        }
    }
    out
}

/// The fits as a table, one row per group, followed by the warnings: sensor, group, samples,
/// fitted `beta_dB` and `alpha` with their standard errors, `R^2` and the RMS residual in dB.
pub fn format_report(fits: &[GroupFit], sensors: &[Sensor]) -> String {
    let mut out = format!(
        "{:<8} {:<28} {:>6} {:>9} {:>7} {:>7} {:>7} {:>7} {:>7}\n",
        "sensor", "region", "n", "beta_dB", "+-", "alpha", "+-", "R^2", "rms_dB"
    );
    for g in fits {
        let name = &sensors[g.sensor].name;
        match g.fit {
            Some(f) => out.push_str(&format!(
                "{:<8} {:<28} {:>6} {:>9.3} {:>7.3} {:>7.4} {:>7.4} {:>7.4} {:>7.3}\n",
                name, g.name, g.n, f.beta_db, f.beta_db_se, f.alpha, f.alpha_se, f.r_squared, f.rms_db
            )),
            None => out.push_str(&format!("{:<8} {:<28} {:>6}   (no fit)\n", name, g.name, g.n)),
        }
    }
    for g in fits {
        for w in &g.warnings {
            out.push_str(&format!("warning: {} / {}: {w}\n", sensors[g.sensor].name, g.name));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::generate::{generate_samples, GenerateOptions};
    use crate::model::channel::db_to_linear;

    #[test]
    fn line_fit_is_exact_on_a_line_and_reports_its_quality() {
        let pts: Vec<(f64, f64)> = (0..20).map(|i| (i as f64, -30.0 - 2.5 * i as f64)).collect();
        let f = fit_line(&pts).unwrap();
        assert!((f.beta_db + 30.0).abs() < 1e-9 && (f.alpha - 2.5).abs() < 1e-12);
        assert!((f.r_squared - 1.0).abs() < 1e-12 && f.rms_db < 1e-9);
        assert!(fit_line(&[(1.0, 2.0)]).is_none());
        assert!(fit_line(&[(1.0, 2.0), (1.0, 3.0), (1.0, 4.0)]).is_none());
        // Alternating +-1 residuals: RMS 1 dB.
        let noisy: Vec<(f64, f64)> = (0..200)
            .map(|i| (i as f64 * 0.1, -30.0 - 2.0 * i as f64 * 0.1 + if i % 2 == 0 { 1.0 } else { -1.0 }))
            .collect();
        let f = fit_line(&noisy).unwrap();
        assert!((f.rms_db - 1.0).abs() < 0.01, "{}", f.rms_db);
    }

    /// The truth: the factory with s2's scenario region (fitted on its own) and s1 with the
    /// shadows derived from the obstacles carrying a known NLoS loss (fitted pooled).
    fn truth_and_layouts() -> (Scenario, Scenario, Vec<SensorLayout>) {
        let plain = Scenario::load("factory").unwrap();
        let floor = Floor::of_scenario(&plain);
        let mut truth = plain.clone();
        let s1 = &mut truth.mission.sensors[0];
        s1.default_loss = PathLoss { beta: db_to_linear(-28.0), alpha: 2.0 };
        s1.regions = derive_regions(
            s1.position,
            &plain.obstacles,
            &plain.obstacle_names,
            &floor,
            PathLoss { beta: db_to_linear(-41.0), alpha: 3.4 },
        )
        .unwrap();
        let layouts = plain.mission.sensors.iter().map(|s| SensorLayout::of(s, &plain, &floor).unwrap()).collect();
        (plain, truth, layouts)
    }

    /// Recovers (beta, alpha) of every group at 0, 2, 4 and 8 dB of shadowing. Tolerance: exact
    /// (1e-9) without noise; with noise, within 4 of the fit's own standard errors and within a
    /// stated absolute bound (|d alpha| <= 0.05 sigma/dB, |d beta| <= 0.5 sigma/dB dB, i.e. 0.4 and
    /// 4 dB at 8 dB). Graceful degradation: the RMS residual tracks the noise (within 10 %),
    /// the standard errors grow in proportion to it, and R^2 falls as it grows.
    #[test]
    fn recovers_known_path_loss_per_region_across_noise_levels() {
        let (plain, truth, layouts) = truth_and_layouts();
        let link = plain.mission.link;
        let floor = Floor::of_scenario(&plain);
        let mut last_r2 = [f64::INFINITY; 4];
        let mut last_se = [0.0; 4];
        for noise_db in [0.0, 2.0, 4.0, 8.0] {
            let opts = GenerateOptions { n: 4000, noise_db, seed: 11, floor };
            let samples = generate_samples(&truth, &opts).unwrap();
            let fits = fit_channel(&samples, &plain.mission.sensors, &layouts, &link);
            assert_eq!(fits.len(), 4, "s1: default + pooled shadows; s2: default + machine-shadow");
            for (i, g) in fits.iter().enumerate() {
                let f = g.fit.unwrap_or_else(|| panic!("{} unfitted", g.name));
                let ts = &truth.mission.sensors[g.sensor];
                let t = match g.group {
                    FitGroup::Default => ts.default_loss,
                    FitGroup::Region(j) => ts.regions[j].loss,
                    FitGroup::Shadows => ts.regions[0].loss,
                };
                let (tb, ta) = (10.0 * t.beta.log10(), t.alpha);
                let (db, da) = ((f.beta_db - tb).abs(), (f.alpha - ta).abs());
                assert!(g.n >= 100 && g.warnings.is_empty(), "{}: n {} {:?}", g.name, g.n, g.warnings);
                if noise_db == 0.0 {
                    assert!(db < 1e-9 && da < 1e-9, "{}: {db} {da}", g.name);
                    assert!(f.rms_db < 1e-9);
                } else {
                    assert!(da <= 4.0 * f.alpha_se && db <= 4.0 * f.beta_db_se, "{} at {noise_db} dB: {f:?}", g.name);
                    assert!(da <= 0.05 * noise_db && db <= 0.5 * noise_db, "{} at {noise_db} dB: {f:?}", g.name);
                    assert!((f.rms_db / noise_db - 1.0).abs() < 0.1, "{}: rms {} at {noise_db}", g.name, f.rms_db);
                    if last_se[i] > 0.0 {
                        assert!(f.alpha_se > 1.5 * last_se[i], "{}: se grows with the noise", g.name);
                    }
                    last_se[i] = f.alpha_se;
                }
                assert!(f.r_squared < last_r2[i] + 1e-12, "{}: R^2 {} after {}", g.name, f.r_squared, last_r2[i]);
                last_r2[i] = f.r_squared;
            }
        }
    }

    #[test]
    fn warns_on_few_samples_and_implausible_exponents() {
        let (plain, truth, layouts) = truth_and_layouts();
        let floor = Floor::of_scenario(&plain);
        let samples = generate_samples(&truth, &GenerateOptions { n: 12, noise_db: 0.0, seed: 3, floor }).unwrap();
        let fits = fit_channel(&samples, &plain.mission.sensors, &layouts, &plain.mission.link);
        assert!(fits.iter().any(|g| g.warnings.iter().any(|w| matches!(w, FitWarning::TooFewSamples(_)))));
        assert!(fits.iter().all(|g| g.n >= MIN_SAMPLES || g.writable().is_none()));
        // Received power growing with range: a negative exponent, never written.
        let s = &plain.mission.sensors[1];
        let rising: Vec<ChannelSample> = (1..=20)
            .map(|i| ChannelSample {
                line: i,
                position: s.position + crate::model::geometry::Vec2::new(-(i as f64) * 0.3, 0.1),
                sensor: 1,
                rx_dbm: -60.0 + i as f64,
            })
            .collect();
        let fits = fit_channel(&rising, &plain.mission.sensors, &layouts, &plain.mission.link);
        let g = fits.iter().find(|g| g.sensor == 1 && g.n == 20).unwrap();
        assert!(matches!(g.warnings[..], [FitWarning::ExponentOutOfDomain(a)] if a < 0.0), "{:?}", g.warnings);
        assert!(g.writable().is_none());
    }
}
