//! The radio channel: region-aware path loss, the true spectral efficiency, and its
//! majorization-minimization (MM) surrogate.
//!
//! Path gain of sensor k at position z in region l: `G = beta_l ||z - a_k||^(-alpha_l)`.
//! Spectral efficiency: `Gamma = log2(1 + N G p / sigma^2)`, with `N` the array gain of the
//! server's antennas (maximum-ratio combining over N antennas multiplies the SNR by N; set it
//! to 1 for the single-antenna formula).
//!
//! Surrogate (docs/design.md, section 2): with `x = r^alpha`, `y = r*^alpha` and
//! `1/x >= 2/y - x/y^2`, `Gamma >= Gamma~ = log2(1 + c (2 - rho))`,
//! `c = N beta p / (sigma^2 r*^alpha)`, `rho = (r / r*)^alpha`, tight in value and gradient at
//! `r = r*`. It is evaluated as
//! `log2(c) + log2(k - rho)` with `k = 2 + 1/c`, which keeps the exponential cone's argument
//! near 1 instead of near the SNR.
//!
//! Region boundaries make the true rate jump. The surrogate fixes the iterate's region, so on
//! its own it over-rates a step into a region of lower gain (an NLoS shadow). For each such
//! region within reach, a [`RegionCut`] subtracts `slope * max(0, offset - n.z)`: zero at and
//! near the iterate, at least the largest rate drop everywhere inside the region's convex hull.
//! The cut surrogate stays concave, tight in value and gradient at the iterate, and a lower
//! bound of the region-aware rate within reach, so MM keeps its monotone descent across region
//! boundaries.

use super::geometry::{point_in_simple_polygon, ConvexPolygon2, PolygonError, Vec2};

/// Smallest distance to a sensor the surrogate is built at, metres: keeps `r*` away from 0.
pub const SURROGATE_MIN_RANGE: f64 = 0.2;
/// Smallest distance used in the true rate, metres (a numerical floor, not a model).
const TRUE_MIN_RANGE: f64 = 1e-6;

/// Path-loss parameters of one region: gain at 1 m and exponent.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct PathLoss {
    /// Linear path gain at 1 m (`beta`).
    pub beta: f64,
    /// Path-loss exponent (`alpha >= 1`).
    pub alpha: f64,
}

/// One sub-region of the map with its own path loss (for example the NLoS shadow of a box).
/// Serialized without its hull, which deserialization recomputes.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(try_from = "RegionData", into = "RegionData")]
pub struct Region {
    /// A name for reports.
    pub name: String,
    /// Simple polygon (convex or not), world frame.
    pub vertices: Vec<Vec2>,
    /// Path loss inside the region.
    pub loss: PathLoss,
    /// Whether the region is line-of-sight.
    pub los: bool,
    hull: ConvexPolygon2,
}

/// The serialized form of a [`Region`].
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
struct RegionData {
    name: String,
    #[schemars(with = "Vec<[f64; 2]>")] // nalgebra writes a vector as [x, y]
    vertices: Vec<Vec2>,
    loss: PathLoss,
    los: bool,
}

impl From<Region> for RegionData {
    fn from(r: Region) -> Self {
        Self { name: r.name, vertices: r.vertices, loss: r.loss, los: r.los }
    }
}

impl TryFrom<RegionData> for Region {
    type Error = PolygonError;
    fn try_from(d: RegionData) -> Result<Self, PolygonError> {
        Region::new(d.name, d.vertices, d.loss, d.los)
    }
}

impl Region {
    /// A region; its convex hull (computed by parry) carries the cuts of the surrogate.
    pub fn new(name: String, vertices: Vec<Vec2>, loss: PathLoss, los: bool) -> Result<Self, PolygonError> {
        let points: Vec<parry2d_f64::math::Vector> =
            vertices.iter().map(|v| parry2d_f64::math::Vector::new(v.x, v.y)).collect();
        let hull = parry2d_f64::shape::ConvexPolygon::from_convex_hull(&points).ok_or(PolygonError::Degenerate(0))?;
        let hull_vertices: Vec<Vec2> = hull.points().iter().map(|p| Vec2::new(p.x, p.y)).collect();
        let hull = ConvexPolygon2::new(&hull_vertices)?;
        Ok(Self { name, vertices, loss, los, hull })
    }

    /// The region's convex hull.
    pub fn hull(&self) -> &ConvexPolygon2 {
        &self.hull
    }
}

/// A linear cut of the rate surrogate in front of a region of lower gain: the surrogate loses
/// `slope * max(0, offset - normal . z)` bit/s/Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionCut {
    /// Outward unit normal of the hull edge that separates the iterate from the region.
    pub normal: Vec2,
    /// `c + eps`: the edge's offset moved halfway towards the iterate.
    pub offset: f64,
    /// `(largest rate drop + 0.05) / eps`, bit/s/Hz per metre.
    pub slope: f64,
}

impl RegionCut {
    /// The loss `slope * max(0, offset - normal . z)` at `z`.
    pub fn loss(&self, z: Vec2) -> f64 {
        self.slope * (self.offset - self.normal.dot(&z)).max(0.0)
    }
}

/// The transmit powers a sensor may have, watts, inclusive: from 1 uW (-30 dBm) to 10 W
/// (+40 dBm), beyond every radio a factory sensor carries. Outside this range the rate
/// surrogate's numbers leave what the cones can represent (a power of 5e-324 W made every
/// program infeasible). Scenario files and control requests are checked against it.
pub const POWER_RANGE_W: (f64, f64) = (1e-6, 10.0);

/// Whether `power_w` is a transmit power the planner can use ([`POWER_RANGE_W`]).
pub fn power_in_range(power_w: f64) -> bool {
    power_w.is_finite() && (POWER_RANGE_W.0..=POWER_RANGE_W.1).contains(&power_w)
}

/// A wireless sensor and the regions of its map.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Sensor {
    /// A name for reports.
    pub name: String,
    /// Position `(a_k, b_k)`, metres.
    #[schemars(with = "[f64; 2]")] // nalgebra writes a vector as [x, y]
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
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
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
        self.surrogate_with_loss(z_star, self.loss_at(z_star), link)
    }

    /// The surrogate at `z*` built with path loss `loss`.
    fn surrogate_with_loss(&self, z_star: Vec2, loss: PathLoss, link: &LinkBudget) -> RateSurrogate {
        let r_star = (z_star - self.position).norm().max(SURROGATE_MIN_RANGE);
        let c = link.array_gain * loss.beta * self.power_w / (link.noise_w * r_star.powf(loss.alpha));
        RateSurrogate { r_star, alpha: loss.alpha, c }
    }
}

impl Sensor {
    /// Rate at range `r` with the given path loss.
    fn rate_with(&self, loss: PathLoss, r: f64, link: &LinkBudget) -> f64 {
        (link.array_gain * loss.beta * r.max(TRUE_MIN_RANGE).powf(-loss.alpha) * self.power_w / link.noise_w).ln_1p()
            / std::f64::consts::LN_2
    }

    /// The surrogate at `z*` and the cuts that keep it a lower bound of the region-aware rate
    /// within `reach` metres of `z*`. For each region not containing `z*` whose rate is lower
    /// than the iterate region's somewhere in range, and whose convex hull lies within reach:
    /// - if a hull edge separates `z*` from the region by more than [`CUT_MIN_SEPARATION`], a
    ///   cut in front of that edge (tight at `z*`);
    /// - if `z*` is closer than that (or inside the hull) and the region's rate is lower over the
    ///   whole range, the surrogate is built with the region's path loss instead: a valid but not
    ///   tight bound, which spares the program a near-vertical cut;
    /// - otherwise nothing (MM may then reject a step into the region and shrink its trust
    ///   region).
    pub fn surrogate_with_cuts(&self, z_star: Vec2, reach: f64, link: &LinkBudget) -> (RateSurrogate, Vec<RegionCut>) {
        let here = self.loss_at(z_star);
        let r_star = (z_star - self.position).norm();
        let (r_lo, r_hi) = ((r_star - reach).max(TRUE_MIN_RANGE), r_star + reach);
        // Rate drop from `from` into each region over the range in reach, and the region's
        // separating hull edge (normal, offset, separation of z*).
        let drops = |from: PathLoss, region: &Region| -> Vec<f64> {
            (0..=8)
                .map(|i| {
                    let r = r_lo + (r_hi - r_lo) * i as f64 / 8.0;
                    self.rate_with(from, r, link) - self.rate_with(region.loss, r, link)
                })
                .collect()
        };
        let separating = |region: &Region| {
            let hull = region.hull();
            hull.normals()
                .iter()
                .zip(hull.offsets())
                .map(|(n, c)| (*n, *c, n.dot(&z_star) - c))
                // The last of the largest, as `max_by` would pick (a hull always has edges).
                .fold((Vec2::new(1.0, 0.0), f64::INFINITY, f64::NEG_INFINITY), |best, e| {
                    if e.2.total_cmp(&best.2).is_ge() {
                        e
                    } else {
                        best
                    }
                })
        };
        let outside: Vec<&Region> =
            self.regions.iter().filter(|r| !point_in_simple_polygon(&r.vertices, z_star)).collect();
        // First pass: the path loss the surrogate is built with (the iterate's, or that of a
        // lower region whose edge the iterate sits on).
        let mut loss = here;
        for region in &outside {
            let d = drops(here, region);
            let delta = separating(region).2;
            if delta <= CUT_MIN_SEPARATION
                && d.iter().all(|x| *x > 0.0)
                && self.rate_with(region.loss, r_star.max(TRUE_MIN_RANGE), link)
                    < self.rate_with(loss, r_star.max(TRUE_MIN_RANGE), link)
            {
                loss = region.loss;
            }
        }
        // Second pass: cuts against that loss in front of every other region of lower rate.
        let mut cuts = Vec::new();
        for region in &outside {
            let jump = drops(loss, region).into_iter().fold(f64::NEG_INFINITY, f64::max);
            let (normal, c, delta) = separating(region);
            if jump <= 0.0 || delta > reach || delta <= CUT_MIN_SEPARATION {
                continue;
            }
            let eps = delta / 2.0;
            cuts.push(RegionCut { normal, offset: c + eps, slope: (jump + 0.05) / eps });
        }
        (self.surrogate_with_loss(z_star, loss, link), cuts)
    }
}

/// Below this separation from a region of lower rate (metres) the surrogate takes the region's
/// path loss rather than a cut (see [`Sensor::surrogate_with_cuts`]).
pub const CUT_MIN_SEPARATION: f64 = 0.02;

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
            regions: vec![Region::new(
                "shadow".into(),
                vec![Vec2::new(2.0, -1.0), Vec2::new(8.0, -1.0), Vec2::new(8.0, 1.0), Vec2::new(2.0, 1.0)],
                PathLoss { beta: db_to_linear(-42.0), alpha: 3.5 },
                false,
            )
            .unwrap()],
        }
    }

    /// With its region cuts, the surrogate at an iterate in line of sight next to the NLoS shadow
    /// is a lower bound of the region-aware rate on a grid around the iterate (inside the shadow
    /// too), and tight in value and gradient at the iterate.
    #[test]
    fn cut_surrogate_bounds_the_region_aware_rate() {
        let (s, l) = (sensor(), link());
        let reach = 0.8;
        for z_star in [Vec2::new(4.0, 1.3), Vec2::new(1.5, 0.2), Vec2::new(5.0, -1.6)] {
            assert!(s.los_at(z_star));
            let (sur, cuts) = s.surrogate_with_cuts(z_star, reach, &l);
            assert_eq!(sur, s.surrogate_at(z_star, &l));
            assert_eq!(cuts.len(), 1, "one shadow within reach of {z_star:?}");
            let value = |z: Vec2| sur.value((z - s.position).norm()) - cuts.iter().map(|c| c.loss(z)).sum::<f64>();
            let mut inside = 0;
            for i in -20..=20 {
                for j in -20..=20 {
                    let z = z_star + Vec2::new(i as f64, j as f64) * (reach / 20.0);
                    inside += usize::from(!s.los_at(z));
                    assert!(value(z) <= s.rate(z, &l) + 1e-9, "bound fails at {z:?} (iterate {z_star:?})");
                }
            }
            assert!(inside > 0, "the grid reaches into the shadow");
            assert!((value(z_star) - s.rate(z_star, &l)).abs() < 1e-9);
            let h = 1e-6;
            for d in [Vec2::new(h, 0.0), Vec2::new(0.0, h)] {
                let slope_true = (s.rate(z_star + d, &l) - s.rate(z_star - d, &l)) / (2.0 * h);
                let slope_cut = (value(z_star + d) - value(z_star - d)) / (2.0 * h);
                assert!((slope_true - slope_cut).abs() < 1e-5, "{slope_true} vs {slope_cut}");
            }
        }
        // Far from the shadow no cut is needed.
        assert!(s.surrogate_with_cuts(Vec2::new(-5.0, 5.0), reach, &l).1.is_empty());
        // On the shadow's edge the surrogate takes the shadow's path loss: still a lower bound.
        let edge = Vec2::new(4.0, 1.01);
        let (sur, cuts) = s.surrogate_with_cuts(edge, reach, &l);
        assert!(cuts.is_empty());
        assert_eq!(sur.alpha, 3.5);
        for i in -20..=20 {
            for j in -20..=20 {
                let z = edge + Vec2::new(i as f64, j as f64) * (reach / 20.0);
                assert!(sur.value((z - s.position).norm()) <= s.rate(z, &l) + 1e-9, "bound fails at {z:?}");
            }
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
