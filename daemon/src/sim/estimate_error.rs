//! How well perception estimated each mover's velocity, against the truth, over a lidar run.
//!
//! At each scan a mover counts as seen when a perceived piece lies within [`ASSOCIATION_M`] of
//! its true shape at the scan's time; of those pieces the deepest into the shape (else the
//! nearest) is its estimate, and the estimate's velocity (zero for a piece published as static)
//! is compared with the mover's true velocity. An estimate is usable within [`USABLE_MPS`] of
//! the truth. Per mover: the scans it was seen in, the RMSE and the largest error over them,
//! and the time from its first sighting while it moves to the first usable estimate after it.
//! Also counted: pieces published as moving that lie on no mover ([`Phantoms`]).
//! A path mover reverses or turns at its waypoints without slowing: until the filter follows,
//! the error there is up to twice its speed, which the RMSE and the largest error show and the
//! median does not.

use serde::Serialize;

use super::world::World;
use crate::model::geometry::{separation, ConvexPolygon2, Pose2};
use crate::model::motion::ObstacleMotion;
use crate::scenario::mover::{PathMode, Script};
use crate::scenario::Scenario;
use crate::stats::quantile;

/// A piece this close to a mover's true shape (metres) is a sighting of it: three sigma of the
/// inflation plus the scan's own spacing at a few metres.
pub const ASSOCIATION_M: f64 = 0.15;
/// An estimate within this of the true velocity (m/s, vector difference) is usable.
pub const USABLE_MPS: f64 = 0.2;
/// Slower than this (m/s) a mover counts as standing.
const MOVING_MPS: f64 = 0.05;

/// One mover's estimates over a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MoverEstimate {
    /// The obstacle's name in the scenario.
    pub name: String,
    /// Its script: `twist`, `path back-and-forth`, `path loop` or `path once`.
    pub script: &'static str,
    /// Scans in which it was seen.
    pub scans_seen: usize,
    /// RMSE of the velocity estimate over those scans, m/s (absent: never seen).
    pub rmse_mps: Option<f64>,
    /// The median error over them, m/s.
    pub median_error_mps: Option<f64>,
    /// The largest error over them, m/s.
    pub max_error_mps: Option<f64>,
    /// From its first sighting while moving to the first usable estimate after it, seconds
    /// (absent: never seen moving, or never usable after).
    pub to_usable_s: Option<f64>,
}

struct MoverLog {
    obstacle: usize,
    errors: Vec<f64>,
    first_moving_sighting: Option<f64>,
    usable_at: Option<f64>,
}

/// The movers' estimate errors, scan by scan, and the pieces published as moving that are of
/// no mover.
pub struct EstimateLog {
    movers: Vec<MoverLog>,
    names: Vec<(String, &'static str)>,
    phantoms: Phantoms,
}

/// Pieces published as moving farther than [`ASSOCIATION_M`] from every mover: static clutter
/// (or a wall) that perception took for a mover.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Phantoms {
    /// Scans that published at least one.
    pub scans: usize,
    /// How many, over all scans.
    pub pieces: usize,
}

impl EstimateLog {
    /// An empty log for the scenario's movers.
    pub fn new(scenario: &Scenario) -> Self {
        let movers = scenario.movers.iter().enumerate().filter_map(|(i, m)| m.as_ref().map(|m| (i, m)));
        let (mut logs, mut names) = (Vec::new(), Vec::new());
        for (i, m) in movers {
            logs.push(MoverLog { obstacle: i, errors: Vec::new(), first_moving_sighting: None, usable_at: None });
            names.push((scenario.obstacle_names.get(i).cloned().unwrap_or_default(), script_name(&m.script)));
        }
        Self { movers: logs, names, phantoms: Phantoms::default() }
    }

    /// The phantom movers counted so far.
    pub fn phantoms(&self) -> Phantoms {
        self.phantoms
    }

    /// Records the scan at `t`: `pieces` and `motions` are what perception published.
    pub fn record(&mut self, world: &World<'_>, t: f64, pieces: &[ConvexPolygon2], motions: &[ObstacleMotion]) {
        self.count_phantoms(world, t, pieces, motions);
        for log in &mut self.movers {
            let (Some(shape), Some(mover)) = (world.obstacle_at(log.obstacle, t), world.mover(log.obstacle)) else {
                continue;
            };
            let Some(estimate) = sighting(&shape, pieces, motions) else { continue };
            let truth = mover.velocity(t).0;
            let error = (estimate.velocity - truth).norm();
            log.errors.push(error);
            if truth.norm() > MOVING_MPS && log.first_moving_sighting.is_none() {
                log.first_moving_sighting = Some(t);
            }
            if log.first_moving_sighting.is_some() && log.usable_at.is_none() && error <= USABLE_MPS {
                log.usable_at = Some(t);
            }
        }
    }

    /// Each mover's figures.
    pub fn report(&self) -> Vec<MoverEstimate> {
        self.movers
            .iter()
            .zip(&self.names)
            .map(|(log, (name, script))| {
                let n = log.errors.len();
                let rmse = (n > 0).then(|| (log.errors.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt());
                MoverEstimate {
                    name: name.clone(),
                    script,
                    scans_seen: n,
                    rmse_mps: rmse,
                    median_error_mps: (n > 0).then(|| quantile(&mut log.errors.clone(), 0.5)),
                    max_error_mps: log.errors.iter().copied().reduce(f64::max),
                    to_usable_s: log.first_moving_sighting.zip(log.usable_at).map(|(a, b)| b - a),
                }
            })
            .collect()
    }
}

impl EstimateLog {
    fn count_phantoms(&mut self, world: &World<'_>, t: f64, pieces: &[ConvexPolygon2], motions: &[ObstacleMotion]) {
        let movers: Vec<ConvexPolygon2> =
            self.movers.iter().filter_map(|log| world.obstacle_at(log.obstacle, t)).collect();
        let origin = Pose2::new(0.0, 0.0, 0.0);
        let phantom = |(p, m): (&ConvexPolygon2, &ObstacleMotion)| {
            *m != ObstacleMotion::STATIC && movers.iter().all(|s| separation(p, origin, s).distance > ASSOCIATION_M)
        };
        let n = pieces.iter().zip(motions).filter(|&pm| phantom(pm)).count();
        self.phantoms.pieces += n;
        self.phantoms.scans += usize::from(n > 0);
    }
}

/// The motion of the perceived piece that is a sighting of `shape`: the deepest into it, else
/// the nearest within [`ASSOCIATION_M`].
fn sighting(shape: &ConvexPolygon2, pieces: &[ConvexPolygon2], motions: &[ObstacleMotion]) -> Option<ObstacleMotion> {
    let origin = Pose2::new(0.0, 0.0, 0.0);
    pieces
        .iter()
        .zip(motions)
        .map(|(p, m)| (separation(p, origin, shape).distance, *m))
        .filter(|(d, _)| *d <= ASSOCIATION_M)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, m)| m)
}

fn script_name(script: &Script) -> &'static str {
    match script {
        Script::Twist { .. } => "twist",
        Script::Path { mode: PathMode::BackAndForth, .. } => "path back-and-forth",
        Script::Path { mode: PathMode::Loop, .. } => "path loop",
        Script::Path { mode: PathMode::Once, .. } => "path once",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Vec2;

    /// A mover seen as its true shape with its true velocity has no error; seen as a static
    /// piece, its speed; a piece 3 m off is no sighting. "To usable" runs from the first
    /// sighting while it moves. A moving piece on no mover is a phantom.
    #[test]
    fn errors_are_against_the_true_velocity_of_the_piece_on_the_mover() {
        let sc = Scenario::load("factory-traffic").expect("built in");
        let world = World::new(&sc);
        let (i, mover) = sc.movers.iter().enumerate().find_map(|(i, m)| m.as_ref().map(|m| (i, m))).expect("a mover");
        let t0 = mover.start_delay_s + 1.0;
        let times = [t0, t0 + 0.1, t0 + 0.2];
        let shape = |t| world.obstacle_at(i, t).expect("an obstacle");
        let truth = |t| ObstacleMotion { velocity: mover.velocity(t).0, yaw_rate: 0.0, growth: 0.0 };
        let speed = mover.velocity(t0).0.norm();
        assert!(speed > 0.1, "the mover moves at {t0} s");
        let mut log = EstimateLog::new(&sc);
        log.record(&world, times[0], &[shape(times[0])], &[ObstacleMotion::STATIC]);
        log.record(&world, times[1], &[shape(times[1])], &[truth(times[1])]);
        let far = shape(times[2]).translated(Vec2::new(3.0, 0.0));
        log.record(&world, times[2], &[far], &[truth(times[2])]);
        let report = log.report();
        let r = report.iter().find(|r| r.name == sc.obstacle_names[i]).expect("reported");
        assert_eq!(r.scans_seen, 2);
        assert_eq!(log.phantoms(), Phantoms { scans: 1, pieces: 1 }, "the piece 3 m off moves on no mover");
        assert!((r.max_error_mps.unwrap_or(0.0) - speed).abs() < 1e-9, "{r:?}");
        assert!((r.rmse_mps.unwrap_or(0.0) - speed / 2f64.sqrt()).abs() < 1e-9, "{r:?}");
        assert!((r.to_usable_s.unwrap_or(f64::NAN) - 0.1).abs() < 1e-9, "{r:?}");
        assert!(report.iter().filter(|r| r.name != sc.obstacle_names[i]).all(|r| r.scans_seen == 0));
    }
}
