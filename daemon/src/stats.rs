//! Order statistics, once: every percentile that cldnav prints (demo, bench, simulator, trace
//! summary) is computed here, by nearest rank.

use serde::Serialize;

/// `p`-quantile (`0..=1`) of `values` by nearest rank, `values[round((n - 1) p)]` after sorting
/// `values` in place; NaN for an empty slice.
pub fn quantile(values: &mut [f64], p: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    if values.is_empty() {
        return f64::NAN;
    }
    values[((values.len() - 1) as f64 * p).round() as usize]
}

/// The four order statistics cldnav reports of a sample: median, 90th and 99th percentiles and
/// the largest value (nearest rank; NaN for an empty sample).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Percentiles {
    /// Median.
    pub p50: f64,
    /// 90th percentile.
    pub p90: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
}

impl Percentiles {
    /// The percentiles of `values` (copied; the input keeps its order).
    pub fn of(values: &[f64]) -> Self {
        let mut v = values.to_vec();
        Self {
            p50: quantile(&mut v, 0.5),
            p90: quantile(&mut v, 0.9),
            p99: quantile(&mut v, 0.99),
            max: quantile(&mut v, 1.0),
        }
    }

    /// `[p50, p90, p99, max]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.p50, self.p90, self.p99, self.max]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let ms: Vec<f64> = (1..=101).rev().map(f64::from).collect();
        let p = Percentiles::of(&ms);
        assert_eq!((p.p50, p.p90, p.p99, p.max), (51.0, 91.0, 100.0, 101.0));
        assert!(Percentiles::of(&[]).p50.is_nan());
    }

    #[test]
    fn nearest_rank_on_an_even_count() {
        let v: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        let p = Percentiles::of(&v);
        // round(99 * 0.5) = 50 (ties away from zero) -> the 51st smallest.
        assert_eq!((p.p50, p.p90, p.p99, p.max), (51.0, 90.0, 99.0, 100.0));
        assert!(Percentiles::of(&[]).p50.is_nan());
        assert_eq!(Percentiles::of(&[3.0]).to_array(), [3.0; 4]);
    }
}
