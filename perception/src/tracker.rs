//! Clusters followed over time: a constant-velocity Kalman filter per track.
//!
//! Each track's state is its cluster's hull-vertex centroid and velocity, `[x, y, vx, vy]`,
//! propagated with white acceleration noise of spectral density `accel_noise^2`. Two
//! measurements correct it:
//! - the centroid measured in each scan (noise `centroid_sigma` and a quarter of the cluster's
//!   width, [`Sighting`]), for the position and for association;
//! - once the track has an outline 0.6 s old, the velocity of its surface: the translation that
//!   lays the new returns best on that outline (`outline.rs`), over the time between, its noise
//!   from the fit (a face constrains its normal; a face sliding along itself says nothing along
//!   it except at its ends). The centroid is of the part in view and moves whenever the view
//!   changes; the surface does not. With the centroid alone a forklift passing side-on was
//!   estimated at 1.0 m/s for 1.2, 0.16 m/s off sideways.
//!
//! Association is greedy on the Mahalanobis distance of the measured centroid to each track's
//! prediction, nearest pair first, gated at the 99 % level of two degrees of freedom (9.21). A
//! centroid no track takes starts a tentative track; a track is confirmed after `confirm_hits`
//! associations, and dropped when it has gone unseen for `max_unseen_s` (a tentative one at its
//! first miss). A confirmed track is fast once its speed exceeds `moving_speed` and slow again
//! below half of it (hysteresis: a walking person who pauses is not flipped every scan). It is
//! published as moving only when it is fast and its newest returns are not still against the
//! outline it drew 0.6 s before (`outline.rs`): a static box seen from a moving robot slides
//! its centroid along its face, but its returns stay on its surface; a still track's velocity
//! restarts from zero. A moving track's growth is twice the velocity's standard deviation
//! (largest axis), so the planner's margin covers what the filter does not know; a static one
//! is published as standing still.

use nalgebra::{Matrix2, Matrix2x4, Matrix4, Vector2, Vector4};

/// Chi-square gate of two degrees of freedom at 99 %.
const GATE: f64 = 9.21;
/// Consecutive judgements that find a track not still before it is published as moving.
const UNSTILL_JUDGEMENTS: u32 = 2;
/// Most outlines a track keeps (a scan rate beyond 100 Hz compares with a younger outline).
const MAX_OUTLINES: usize = 64;

/// Settings of the tracker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerSettings {
    /// Acceleration noise, m/s^2 (spectral density `accel_noise^2`).
    pub accel_noise: f64,
    /// Noise of a measured centroid, metres.
    pub centroid_sigma: f64,
    /// Velocity uncertainty of a new track, m/s.
    pub initial_speed_sigma: f64,
    /// Associations before a track is confirmed.
    pub confirm_hits: u32,
    /// How long a confirmed track may go unseen before it is dropped, seconds.
    pub max_unseen_s: f64,
    /// Speed above which a track is moving (static again below half of it), m/s.
    pub moving_speed: f64,
}

impl Default for TrackerSettings {
    fn default() -> Self {
        Self {
            accel_noise: 0.5,
            centroid_sigma: 0.05,
            initial_speed_sigma: 1.5,
            confirm_hits: 3,
            max_unseen_s: 0.5,
            moving_speed: 0.25,
        }
    }
}

/// One followed cluster.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Stable identity while the track lives.
    pub id: u64,
    x: Vector4<f64>,
    p: Matrix4<f64>,
    hits: u32,
    last_seen_s: f64,
    moving: bool,
    /// The returns of the associations since the newest one at least `outline::LOOK_BACK_S`
    /// old, with their times, newest last.
    outlines: std::collections::VecDeque<(f64, Vec<parry2d_f64::math::Vector>)>,
    /// Consecutive judgements, up to the newest, that found it not still.
    unstill: u32,
    /// Whether that comparison has been made (the track is `LOOK_BACK_S` old).
    judged: bool,
}

impl Track {
    /// Whether it has been associated often enough to be trusted.
    pub fn confirmed(&self, s: &TrackerSettings) -> bool {
        self.hits >= s.confirm_hits
    }

    /// Whether it is classified as moving: fast enough, and its newest returns compared with
    /// the outline it drew `outline::LOOK_BACK_S` before and not found still (`outline.rs`).
    pub fn moving(&self) -> bool {
        self.moving && self.judged && self.unstill >= UNSTILL_JUDGEMENTS
    }

    /// Whether its speed alone classifies it as moving (the hysteresis on the speed).
    pub fn fast(&self) -> bool {
        self.moving
    }

    /// Records the returns of this association, at `time_s`, and whether they are still
    /// against the outline of [`crate::outline::LOOK_BACK_S`] before, within `tolerance`
    /// (`outline::compare`, weighed against the track's velocity); a still track's velocity
    /// restarts from zero (what it showed was its outline sliding).
    pub(crate) fn observe_outline(
        &mut self,
        points: Vec<parry2d_f64::math::Vector>,
        time_s: f64,
        tolerance: f64,
        s: &TrackerSettings,
    ) {
        use crate::outline::{compare, LOOK_BACK_S};
        // Outlines that a newer one at least LOOK_BACK_S old replaces are not needed again.
        let old_enough = |t: f64| time_s - t >= LOOK_BACK_S - 1e-6;
        while self.outlines.get(1).is_some_and(|(t, _)| old_enough(*t)) || self.outlines.len() >= MAX_OUTLINES {
            self.outlines.pop_front();
        }
        let earlier = self.outlines.front().filter(|(t, _)| old_enough(*t));
        let velocity = parry2d_f64::math::Vector::new(self.x[2], self.x[3]);
        let judged = earlier.and_then(|(t, old)| {
            let dt = time_s - t;
            compare(&points, old, velocity * dt, tolerance).map(|c| (dt, c))
        });
        self.judged = judged.is_some();
        match judged {
            Some((_, c)) if c.still => {
                self.unstill = 0;
                // Velocity zero, with a new track's uncertainty and no correlation with the
                // position.
                self.x.fixed_rows_mut::<2>(2).fill(0.0);
                self.p.fixed_view_mut::<2, 4>(2, 0).fill(0.0);
                self.p.fixed_view_mut::<4, 2>(0, 2).fill(0.0);
                self.p[(2, 2)] = s.initial_speed_sigma.powi(2);
                self.p[(3, 3)] = s.initial_speed_sigma.powi(2);
                self.moving = false;
            }
            Some((dt, c)) => {
                self.unstill = self.unstill.saturating_add(1);
                if dt > 0.0 {
                    correct_velocity(self, c.shift / dt, c.information, dt);
                    classify(self, s);
                }
            }
            None => self.unstill = 0,
        }
        self.outlines.push_back((time_s, points));
    }

    /// The estimated velocity, m/s.
    pub fn velocity(&self) -> [f64; 2] {
        [self.x[2], self.x[3]]
    }

    /// The velocity's standard deviation along its most uncertain axis, m/s.
    pub fn speed_sigma(&self) -> f64 {
        let v = self.p.fixed_view::<2, 2>(2, 2).into_owned();
        v.symmetric_eigenvalues().max().max(0.0).sqrt()
    }
}

/// A cluster as the tracker measures it: its centroid and how wide it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sighting {
    /// The hull-vertex centroid of its returns, metres.
    pub centroid: [f64; 2],
    /// The largest distance between two of its returns, metres.
    pub width: f64,
}

impl Sighting {
    /// The centroid's noise: `centroid_sigma`, and a quarter of the width. The centroid is of
    /// the part in view, which changes as the view does: a face that comes into view or goes
    /// out of it moves the centroid by up to half the width, two sigma of this. Without it a
    /// forklift seen side-on, then corner-on, jumped out of its track's gate and was born
    /// again, standing, every second or so.
    fn sigma(&self, s: &TrackerSettings) -> f64 {
        s.centroid_sigma.hypot(0.25 * self.width)
    }
}

/// The tracks, and the clock they were last updated at.
#[derive(Debug, Clone, Default)]
pub struct Tracker {
    tracks: Vec<Track>,
    next_id: u64,
    time_s: Option<f64>,
}

impl Tracker {
    /// The live tracks.
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// Track `k`, to record what it was seen as.
    pub(crate) fn track_mut(&mut self, k: usize) -> Option<&mut Track> {
        self.tracks.get_mut(k)
    }

    /// Predicts every track to `time_s`, associates the `sighted` clusters, corrects, starts
    /// and drops tracks; returns the track index of each sighting. A clock that runs backwards
    /// or jumps by more than `max_unseen_s` starts afresh.
    pub fn update(&mut self, time_s: f64, sighted: &[Sighting], s: &TrackerSettings) -> Vec<usize> {
        let dt = self.time_s.map_or(0.0, |t| time_s - t);
        if !(0.0..=s.max_unseen_s).contains(&dt) {
            self.tracks.clear();
        }
        let dt = dt.clamp(0.0, s.max_unseen_s);
        self.time_s = Some(time_s);
        for t in &mut self.tracks {
            predict(t, dt, s);
        }
        let assigned = self.associate(sighted, s);
        let mut out = vec![usize::MAX; sighted.len()];
        for (c, slot) in assigned.iter().enumerate() {
            match slot {
                Some(k) => {
                    correct(&mut self.tracks[*k], &sighted[c], s);
                    self.tracks[*k].last_seen_s = time_s;
                    out[c] = *k;
                }
                None => {
                    self.tracks.push(new_track(self.next_id, &sighted[c], time_s, s));
                    self.next_id += 1;
                    out[c] = self.tracks.len() - 1;
                }
            }
        }
        for t in &mut self.tracks {
            classify(t, s);
        }
        self.drop_unseen(time_s, s, &mut out);
        out
    }

    /// Greedy association, nearest gated pair first.
    fn associate(&self, sighted: &[Sighting], s: &TrackerSettings) -> Vec<Option<usize>> {
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (c, z) in sighted.iter().enumerate() {
            for (k, t) in self.tracks.iter().enumerate() {
                let d2 = mahalanobis2(t, z, s);
                if d2 <= GATE {
                    pairs.push((d2, c, k));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut by_centroid = vec![None; sighted.len()];
        let mut taken = vec![false; self.tracks.len()];
        for (_, c, k) in pairs {
            if by_centroid[c].is_none() && !taken[k] {
                by_centroid[c] = Some(k);
                taken[k] = true;
            }
        }
        by_centroid
    }

    /// Drops tentative tracks not seen now and confirmed ones unseen for too long, renumbering
    /// `out`.
    fn drop_unseen(&mut self, time_s: f64, s: &TrackerSettings, out: &mut [usize]) {
        let keep: Vec<bool> = self
            .tracks
            .iter()
            .map(|t| {
                let unseen = time_s - t.last_seen_s;
                if t.confirmed(s) {
                    unseen <= s.max_unseen_s
                } else {
                    unseen <= 0.0
                }
            })
            .collect();
        let mut index = vec![usize::MAX; self.tracks.len()];
        let mut next = 0;
        for (k, kept) in keep.iter().enumerate() {
            if *kept {
                index[k] = next;
                next += 1;
            }
        }
        let mut k = 0;
        self.tracks.retain(|_| {
            k += 1;
            keep[k - 1]
        });
        for o in out.iter_mut() {
            *o = index.get(*o).copied().unwrap_or(usize::MAX);
        }
    }
}

fn new_track(id: u64, z: &Sighting, time_s: f64, s: &TrackerSettings) -> Track {
    let (pos, vel) = (z.sigma(s).powi(2), s.initial_speed_sigma.powi(2));
    Track {
        id,
        x: Vector4::new(z.centroid[0], z.centroid[1], 0.0, 0.0),
        p: Matrix4::from_diagonal(&Vector4::new(pos, pos, vel, vel)),
        hits: 1,
        last_seen_s: time_s,
        moving: false,
        outlines: std::collections::VecDeque::new(),
        unstill: 0,
        judged: false,
    }
}

fn predict(t: &mut Track, dt: f64, s: &TrackerSettings) {
    if dt == 0.0 {
        return;
    }
    let mut f = Matrix4::identity();
    f[(0, 2)] = dt;
    f[(1, 3)] = dt;
    let q = s.accel_noise.powi(2);
    let (a, b, c) = (q * dt.powi(3) / 3.0, q * dt.powi(2) / 2.0, q * dt);
    let qm = Matrix4::new(a, 0.0, b, 0.0, 0.0, a, 0.0, b, b, 0.0, c, 0.0, 0.0, b, 0.0, c);
    t.x = f * t.x;
    t.p = f * t.p * f.transpose() + qm;
}

fn h() -> Matrix2x4<f64> {
    Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
}

fn innovation(t: &Track, z: &Sighting, s: &TrackerSettings) -> (Vector2<f64>, Matrix2<f64>) {
    let y = Vector2::new(z.centroid[0] - t.x[0], z.centroid[1] - t.x[1]);
    let cov = h() * t.p * h().transpose() + Matrix2::identity() * z.sigma(s).powi(2);
    (y, cov)
}

fn mahalanobis2(t: &Track, z: &Sighting, s: &TrackerSettings) -> f64 {
    let (y, cov) = innovation(t, z, s);
    cov.try_inverse().map_or(f64::INFINITY, |inv| (y.transpose() * inv * y)[0])
}

fn correct(t: &mut Track, z: &Sighting, s: &TrackerSettings) {
    let (y, cov) = innovation(t, z, s);
    let Some(inv) = cov.try_inverse() else { return };
    let k = t.p * h().transpose() * inv;
    t.x += k * y;
    t.p = (Matrix4::identity() - k * h()) * t.p;
    t.p = 0.5 * (t.p + t.p.transpose());
    t.hits = t.hits.saturating_add(1);
}

/// One sigma of a return's distance to the earlier outline once fitted, metres: the range
/// noise of both scans, the beam spacing on the outline's polyline and its corners.
const FIT_SIGMA_M: f64 = 0.03;
/// The smallest one sigma of a fitted shift along any direction, metres: the fits of
/// consecutive scans share their earlier outline and so are not independent.
const FIT_FLOOR_M: f64 = 0.03;

/// Corrects the velocity with the surface's own: `measured`, the fitted shift over `dt`, its
/// noise from the fit's `information` (a direction no pair constrained tells nothing).
fn correct_velocity(t: &mut Track, measured: parry2d_f64::math::Vector, information: Matrix2<f64>, dt: f64) {
    let Some(shift_cov) = (information / FIT_SIGMA_M.powi(2) + Matrix2::identity() * 1e-9).try_inverse() else {
        return;
    };
    let r = (shift_cov + Matrix2::identity() * FIT_FLOOR_M.powi(2)) / (dt * dt);
    let hv = Matrix2x4::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let y = Vector2::new(measured.x - t.x[2], measured.y - t.x[3]);
    let Some(inv) = (hv * t.p * hv.transpose() + r).try_inverse() else { return };
    let k = t.p * hv.transpose() * inv;
    t.x += k * y;
    t.p = (Matrix4::identity() - k * hv) * t.p;
    t.p = 0.5 * (t.p + t.p.transpose());
}

fn classify(t: &mut Track, s: &TrackerSettings) {
    let speed = Vector2::new(t.x[2], t.x[3]).norm();
    t.moving = if t.moving { speed >= 0.5 * s.moving_speed } else { speed > s.moving_speed };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_velocity_is_recovered_and_a_still_point_stays_static() {
        let s = TrackerSettings::default();
        let mut tr = Tracker::default();
        for k in 0..30 {
            let t = k as f64 * 0.1;
            // A mover at (0.8, -0.3) m/s with +-2 cm of alternating noise, a post at (5, 5).
            let e = if k % 2 == 0 { 0.02 } else { -0.02 };
            let at = |x, y| Sighting { centroid: [x, y], width: 0.0 };
            tr.update(t, &[at(1.0 + 0.8 * t + e, 2.0 - 0.3 * t - e), at(5.0 + e, 5.0)], &s);
        }
        assert_eq!(tr.tracks().len(), 2);
        let mover = &tr.tracks()[0];
        let v = mover.velocity();
        assert!((v[0] - 0.8).abs() < 0.08 && (v[1] + 0.3).abs() < 0.08, "{v:?}");
        assert!(mover.fast() && mover.confirmed(&s), "{mover:?}");
        assert!(!mover.moving(), "no outline compared yet: not published as moving");
        assert!(mover.speed_sigma() < 0.5, "{}", mover.speed_sigma());
        assert!(!tr.tracks()[1].fast());
        // Unseen for longer than max_unseen_s: gone.
        tr.update(3.0, &[], &s);
        tr.update(3.6, &[], &s);
        assert!(tr.tracks().is_empty());
    }
}
