//! Verification against the true shapes, and the braking controls of the plan published when a
//! plan fails it (`super::fallback`).
//!
//! Every obstacle is checked as predicted ([`ObstacleTrack`]): at each plan step against its
//! shape at that step's time, and between consecutive steps against its own motion over the
//! interval ([`between_steps`](super::between_steps)). The clearance of a step is the exact
//! signed distance minus the obstacle's uncertainty margin there (for certain obstacles, the
//! exact distance).

use super::between_steps::{lower_bound, shortfall, Interval};
use super::mission::Robot;
use crate::model::geometry::{separation, Pose2};
use crate::model::kinematics::{Control, State};
use crate::model::motion::ObstacleTrack;

/// The clearance of the footprint at `s` to `track` at step `h`: exact signed distance minus the
/// uncertainty margin.
fn clearance_to(robot: &Robot, s: &State, track: &ObstacleTrack, h: usize) -> f64 {
    separation(&robot.footprint, Pose2::new(s[0], s[1], s[2]), track.at(h)).distance - track.margin(h)
}

/// Clearance of every state `s_1..s_H` to the nearest of `tracks` at that step, metres;
/// `f64::INFINITY` with no obstacles.
pub fn clearances(robot: &Robot, states: &[State], tracks: &[ObstacleTrack]) -> Vec<f64> {
    states
        .iter()
        .enumerate()
        .skip(1)
        .map(|(h, s)| tracks.iter().map(|t| clearance_to(robot, s, t, h)).fold(f64::INFINITY, f64::min))
        .collect()
}

/// The clearance of the footprint at `pose` (step 0) to the nearest of `tracks`.
pub fn clearance_now(robot: &Robot, pose: State, tracks: &[ObstacleTrack]) -> f64 {
    tracks.iter().map(|t| clearance_to(robot, &pose, t, 0)).fold(f64::INFINITY, f64::min)
}

/// The clearance a plan must keep, at the steps and between them, from a robot whose clearance
/// now is `now`: `d_min`, or, for a robot already closer than `d_min` (pushed, braked into it,
/// an obstacle appeared) but not touching, what it has now less the between-step check's
/// [`RESOLUTION`](super::between_steps::RESOLUTION).
///
/// Why less the resolution: the plan's first interval starts at `now`, and a bound that is at
/// most the resolution conservative cannot certify an interval that starts exactly at its
/// target; with `min(d_min, now)` no plan out of such a state ever verified, and a robot braked
/// to 0.09 m of a rack stood there for good (issue 12, found merging the between-step check
/// with issue 11's seeds). The approximation is 1 mm, inside d_min, for a robot already inside it.
pub fn required_clearance(d_min: f64, now: f64) -> f64 {
    if now < d_min {
        now - super::between_steps::RESOLUTION
    } else {
        d_min
    }
}

/// The outcome of checking a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Verification {
    /// Clearance per step `1..=H`.
    pub clearance: Vec<f64>,
    /// Steps whose clearance is below `d_min`.
    pub failing_steps: Vec<usize>,
    /// Steps `h` whose interval from step `h - 1` could not be certified to keep `d_min`.
    pub failing_intervals: Vec<usize>,
    /// `[i][h]`: clearance to obstacle `i` at step `h` (`0..=H`), kept for
    /// [`Verification::interval_shortfalls`].
    per_obstacle: Vec<Vec<f64>>,
}

impl Verification {
    /// Whether every step and every interval between steps keeps at least `d_min`.
    pub fn passed(&self) -> bool {
        self.failing_steps.is_empty() && self.failing_intervals.is_empty()
    }

    /// The smallest clearance over the horizon's steps.
    pub fn min_clearance(&self) -> f64 {
        self.clearance.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The smallest clearance of steps `1..=H` to the obstacles `keep` admits (by index into the
    /// tracks verified against): `(obstacle, step, clearance)`.
    pub(crate) fn closest(&self, keep: impl Fn(usize) -> bool) -> Option<(usize, usize, f64)> {
        let mut best: Option<(usize, usize, f64)> = None;
        for (i, v) in self.per_obstacle.iter().enumerate().filter(|(i, _)| keep(*i)) {
            for (h, c) in v.iter().enumerate().skip(1) {
                if best.is_none_or(|b| c.total_cmp(&b.2).is_lt()) {
                    best = Some((i, h, *c));
                }
            }
        }
        best
    }

    /// The (obstacle, interval) pairs of the plan this verified (the same `states`, `controls`,
    /// `dt`, `tracks` and `d_min` as [`verify`] was given) that the between-step check refuses,
    /// each with the clearance its two steps would need on top ([`shortfall`]): `(index into
    /// tracks, step h ending the interval, extra)`. Reuses the clearances at the steps that
    /// [`verify`] computed.
    pub(crate) fn interval_shortfalls(
        &self,
        robot: &Robot,
        states: &[State],
        controls: &[Control],
        dt: f64,
        tracks: &[ObstacleTrack],
        d_min: f64,
    ) -> Vec<(usize, usize, f64)> {
        let mut out = Vec::new();
        for (i, (t, v)) in tracks.iter().zip(&self.per_obstacle).enumerate() {
            for (k, iv) in intervals(states, controls, dt) {
                if let Some(extra) = shortfall(robot, &iv, t, (v[k], v[k + 1]), d_min) {
                    out.push((i, k + 1, extra));
                }
            }
        }
        out
    }
}

/// Checks the plan `states` (`s_0..s_H`, the exact rollout of `controls` at step `dt`) against
/// every obstacle: clearance `>= d_min` at every step and over every interval between steps.
pub fn verify(
    robot: &Robot,
    states: &[State],
    controls: &[Control],
    dt: f64,
    tracks: &[ObstacleTrack],
    d_min: f64,
) -> Verification {
    // values[i][h]: clearance to obstacle i at step h.
    let values: Vec<Vec<f64>> =
        tracks.iter().map(|t| states.iter().enumerate().map(|(h, s)| clearance_to(robot, s, t, h)).collect()).collect();
    let clearance: Vec<f64> =
        (1..states.len()).map(|h| values.iter().map(|v| v[h]).fold(f64::INFINITY, f64::min)).collect();
    let failing_steps = clearance.iter().enumerate().filter(|(_, c)| **c < d_min).map(|(h, _)| h + 1).collect();
    let mut failing_intervals = Vec::new();
    for (k, iv) in intervals(states, controls, dt) {
        let fails =
            tracks.iter().zip(&values).any(|(t, v)| lower_bound(robot, &iv, t, (v[k], v[k + 1]), d_min) < d_min);
        if fails {
            failing_intervals.push(k + 1);
        }
    }
    Verification { clearance, failing_steps, failing_intervals, per_obstacle: values }
}

/// The intervals of a plan, `k` from step `k` to step `k + 1`, each holding control `k`.
fn intervals<'s>(
    states: &'s [State],
    controls: &'s [Control],
    dt: f64,
) -> impl Iterator<Item = (usize, Interval)> + 's {
    states.windows(2).zip(controls).enumerate().map(move |(k, (pair, control))| {
        (k, Interval { start: pair[0], end: pair[1], control: *control, t0: k as f64 * dt, dt })
    })
}

/// Controls that brake as hard as the rate limits allow, from the applied control to a stop
/// (speed to `max(v_min, 0)`, turn to 0 where the box allows).
pub(crate) fn braking_controls(robot: &Robot, u_prev: Control, horizon: usize, dt: f64) -> Vec<Control> {
    let lim = &robot.limits;
    let target = [lim.min[0].max(0.0), 0.0f64.clamp(lim.min[1], lim.max[1])];
    let mut u = u_prev;
    (0..horizon)
        .map(|_| {
            u = lim.step_towards(u, target, dt);
            u
        })
        .collect()
}
