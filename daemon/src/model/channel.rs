//! The radio channel: region-aware path loss, the true spectral efficiency, and its
//! majorization-minimization (MM) surrogate.
//!
//! Path gain of sensor k at position z in region l: `G = beta_l ||z - a_k||^(-alpha_l)`.
//! Spectral efficiency: `Gamma = log2(1 + N G p / sigma^2)`, with `N` the array gain of the
//! server's antennas (maximum-ratio combining over N antennas multiplies the SNR by N; set it
//! to 1 for the single-antenna formula).
//!
//! Surrogate (DESIGN.md section 2): with `x = r^alpha`, `y = r*^alpha` and `1/x >= 2/y - x/y^2`,
//! `Gamma >= Gamma~ = log2(1 + c (2 - rho))`, `c = N beta p / (sigma^2 r*^alpha)`,
//! `rho = (r / r*)^alpha`, tight in value and gradient at `r = r*`. It is evaluated as
//! `log2(c) + log2(k - rho)` with `k = 2 + 1/c`, which keeps the exponential cone's argument
//! near 1 instead of near the SNR.

use super::geometry::{point_in_simple_polygon, Vec2};

/// Smallest distance to a sensor the surrogate is built at, metres: keeps `r*` away from 0.
pub const SURROGATE_MIN_RANGE: f64 = 0.2;
/// Smallest distance used in the true rate, metres (a numerical floor, not a model).
const TRUE_MIN_RANGE: f64 = 1e-6;

/// Path-loss parameters of one region: gain at 1 m and exponent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathLoss {
    /// Linear path gain at 1 m (`beta`).
    pub beta: f64,
    /// Path-loss exponent (`alpha >= 1`).
    pub alpha: f64,
}

/// One sub-region of the map with its own path loss (for example the NLoS shadow of a box).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// A name for reports.
    pub name: String,
    /// Simple polygon (convex or not), world frame.
    pub vertices: Vec<Vec2>,
    /// Path loss inside the region.
    pub loss: PathLoss,
    /// Whether the region is line-of-sight.
    pub los: bool,
}

/// A wireless sensor and the regions of its map.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// A name for reports.
    pub name: String,
    /// Position `(a_k, b_k)`, metres.
    pub position: Vec2,
    /// Transmit power `p_k`, watts.
    pub power_w: f64,
    /// Index of the model this sensor's data feeds.
    pub model: usize,
    /// Path loss wherever no region applies.
    pub default_loss: PathLoss,
    /// Regions in priority order: the first that contains a point decides its path loss.
    pub regions: Vec<Region>,
}

/// Link-budget constants shared by all sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkBudget {
    /// Noise power `sigma^2`, watts.
    pub noise_w: f64,
    /// Bandwidth `B`, hertz.
    pub bandwidth_hz: f64,
    /// Array gain `N` (number of server antennas under maximum-ratio combining).
    pub array_gain: f64,
}

/// The MM surrogate of one sensor's rate around one iterate position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateSurrogate {
    /// Expansion range `r*`, metres (at least [`SURROGATE_MIN_RANGE`]).
    pub r_star: f64,
    /// Path-loss exponent of the iterate's region.
    pub alpha: f64,
    /// `c = N beta p / (sigma^2 r*^alpha)`.
    pub c: f64,
}

impl RateSurrogate {
    /// `k = 2 + 1/c`: the exponential cone bounds `g <= ln(k - rho)`.
    pub fn k(&self) -> f64 {
        2.0 + 1.0 / self.c
    }

    /// `Gamma~(r) = log2(c) + log2(k - (r/r*)^alpha)`; `-inf` where `k <= rho`.
    pub fn value(&self, r: f64) -> f64 {
        let rho = (r / self.r_star).powf(self.alpha);
        let arg = self.k() - rho;
        if arg <= 0.0 {
            f64::NEG_INFINITY
        } else {
            self.c.log2() + arg.log2()
        }
    }
}

impl Sensor {
    /// Path loss at `z`: that of the first region containing `z`, else the default.
    pub fn loss_at(&self, z: Vec2) -> PathLoss {
        self.regions.iter().find(|r| point_in_simple_polygon(&r.vertices, z)).map_or(self.default_loss, |r| r.loss)
    }

    /// Whether `z` is in a line-of-sight region (or in no region).
    pub fn los_at(&self, z: Vec2) -> bool {
        self.regions.iter().find(|r| point_in_simple_polygon(&r.vertices, z)).is_none_or(|r| r.los)
    }

    /// Signal-to-noise ratio `N beta r^-alpha p / sigma^2` at `z`.
    pub fn snr(&self, z: Vec2, link: &LinkBudget) -> f64 {
        let loss = self.loss_at(z);
        let r = (z - self.position).norm().max(TRUE_MIN_RANGE);
        link.array_gain * loss.beta * r.powf(-loss.alpha) * self.power_w / link.noise_w
    }

    /// True spectral efficiency `Gamma = log2(1 + SNR)`, bit/s/Hz.
    pub fn rate(&self, z: Vec2, link: &LinkBudget) -> f64 {
        self.snr(z, link).ln_1p() / std::f64::consts::LN_2
    }

    /// The surrogate at iterate position `z*`, with the region fixed to that of `z*`.
    pub fn surrogate_at(&self, z_star: Vec2, link: &LinkBudget) -> RateSurrogate {
        let loss = self.loss_at(z_star);
        let r_star = (z_star - self.position).norm().max(SURROGATE_MIN_RANGE);
        let c = link.array_gain * loss.beta * self.power_w / (link.noise_w * r_star.powf(loss.alpha));
        RateSurrogate { r_star, alpha: loss.alpha, c }
    }
}

/// Converts decibels to a linear ratio.
pub fn db_to_linear(db: f64) -> f64 {
    10f64.powf(db / 10.0)
}

/// Converts dBm to watts.
pub fn dbm_to_watts(dbm: f64) -> f64 {
    db_to_linear(dbm - 30.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link() -> LinkBudget {
        LinkBudget { noise_w: dbm_to_watts(-70.0), bandwidth_hz: 1e5, array_gain: 16.0 }
    }

    fn sensor() -> Sensor {
        Sensor {
            name: "s".into(),
            position: Vec2::new(0.0, 0.0),
            power_w: 0.02,
            model: 0,
            default_loss: PathLoss { beta: db_to_linear(-30.0), alpha: 2.2 },
            regions: vec![Region {
                name: "shadow".into(),
                vertices: vec![Vec2::new(2.0, -1.0), Vec2::new(8.0, -1.0), Vec2::new(8.0, 1.0), Vec2::new(2.0, 1.0)],
                loss: PathLoss { beta: db_to_linear(-42.0), alpha: 3.5 },
                los: false,
            }],
        }
    }

    #[test]
    fn rate_matches_closed_form_and_regions() {
        let (s, l) = (sensor(), link());
        let z = Vec2::new(0.0, 3.0);
        let snr = 16.0 * 1e-3 * 3f64.powf(-2.2) * 0.02 / 1e-10;
        assert!((s.rate(z, &l) - (1.0 + snr).log2()).abs() < 1e-9);
        assert!(s.los_at(z) && !s.los_at(Vec2::new(4.0, 0.0)));
        let nlos = 16.0 * db_to_linear(-42.0) * 4f64.powf(-3.5) * 0.02 / 1e-10;
        assert!((s.rate(Vec2::new(4.0, 0.0), &l) - (1.0 + nlos).log2()).abs() < 1e-9);
    }

    /// The surrogate is a global lower bound of the region's rate and touches it, with equal
    /// slope, at the iterate; checked for LoS and NLoS parameters on a grid of positions.
    #[test]
    fn surrogate_is_a_tight_lower_bound() {
        let (s, l) = (sensor(), link());
        for z_star in [Vec2::new(0.0, 3.0), Vec2::new(4.0, 0.5), Vec2::new(0.1, 0.1), Vec2::new(-6.0, 5.0)] {
            let sur = s.surrogate_at(z_star, &l);
            let loss = s.loss_at(z_star);
            let region_rate =
                |r: f64| (1.0 + l.array_gain * loss.beta * r.powf(-loss.alpha) * s.power_w / l.noise_w).log2();
            for i in 1..200 {
                let r = i as f64 * 0.05;
                assert!(sur.value(r) <= region_rate(r) + 1e-9, "bound fails at r={r}, r*={}", sur.r_star);
            }
            let r0 = sur.r_star;
            assert!((sur.value(r0) - region_rate(r0)).abs() < 1e-9);
            let h = 1e-6;
            let slope_true = (region_rate(r0 + h) - region_rate(r0 - h)) / (2.0 * h);
            let slope_sur = (sur.value(r0 + h) - sur.value(r0 - h)) / (2.0 * h);
            assert!((slope_true - slope_sur).abs() < 1e-5 * slope_true.abs().max(1.0), "{slope_true} vs {slope_sur}");
        }
    }
}
