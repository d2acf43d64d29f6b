//! Passages the robot failed to pass, closed to the guide so that it takes another route.
//!
//! The guide lets through every gap at least the robot's width plus `2 d_min` wide, and MM
//! cannot always use one: a tilted gap barely wider than the robot, a corner it cannot turn
//! round without touching. The robot then stands in front of the gap while the guide's
//! shortest route still runs through it, and one alternative (the other side of the first
//! obstacle the route bends round) is not always the way out. So when the robot has stood
//! still for the stall window less one step (the last replan before the progress monitor would
//! report a stall) while no mover is near it (a wait is not a failed passage), the narrowest
//! point of the guide's path ahead of it (within [`LOOK_AHEAD_M`]; the
//! free width across the path, [`narrowest_ahead`]) is closed: a bar [`BAR_WIDTH_M`] thick from
//! the nearest obstacle across the path, to the obstacle on the other side or [`MAX_BAR_M`]
//! long, joins the guide's obstacles (never MM's: no constraint comes of it). The guide's next shortest route avoids it: the next way round,
//! through another gap or round the end of a wall. A passage is closed only if the robot does
//! not stand on the bar and the guide still finds a route with it closed, at most
//! [`MAX_BLOCKED_PASSAGES`] per mission, and not within a stall window of the last one (the
//! robot needs that long to turn round). The progress monitor goes on judging, its samples
//! measured by the new route: it reports `Stalled` while the robot turns round to take it (no
//! progress over the window is the truth), and `Advancing` once the robot drives it. A
//! `Stalled` plan is therefore final only once `Diagnostics::blocked_passages` has stopped
//! rising; the simulator ends a run as a stall only then.
//!
//! The closed passages are part of the warm start and of its recorded state (replay sees the
//! same guide); a new mission forgets them.

use parry2d_f64::math::Vector;
use parry2d_f64::query::{PointQuery, Ray, RayCast};
use serde::{Deserialize, Serialize};

use super::reference::Polyline;
use crate::model::geometry::{ConvexPolygon2, Vec2};

/// How far along the path ahead of the robot the narrowest point is looked for, metres.
pub const LOOK_AHEAD_M: f64 = 1.5;
/// Passages closed at most per mission; beyond it a stall is reported as before.
pub const MAX_BLOCKED_PASSAGES: usize = 4;
/// Thickness of a closing bar, metres.
pub const BAR_WIDTH_M: f64 = 0.1;
/// Length of a bar that meets no obstacle on the far side of the path, metres.
pub const MAX_BAR_M: f64 = 2.0;
/// How far a bar reaches into the obstacles at its ends, metres (no slit for the guide).
const BAR_OVERLAP_M: f64 = 0.02;
/// Spacing of the path samples searched for the narrowest point, metres.
const SAMPLE_M: f64 = 0.05;

/// A passage closed to the guide: a bar from `from` to `to`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BlockedPassage {
    /// Where the bar leaves the obstacle nearest to the narrowest point, world frame, metres.
    pub from: [f64; 2],
    /// Where it ends: on the obstacle across the path, or [`MAX_BAR_M`] from `from`.
    pub to: [f64; 2],
    /// When it was closed (the state's time), seconds.
    pub since_s: f64,
}

impl BlockedPassage {
    /// The bar the guide goes round, reaching [`BAR_OVERLAP_M`] past both ends.
    pub fn polygon(&self) -> Option<ConvexPolygon2> {
        let (a, b) = (Vec2::new(self.from[0], self.from[1]), Vec2::new(self.to[0], self.to[1]));
        let d = b - a;
        let length = d.norm() + 2.0 * BAR_OVERLAP_M;
        ConvexPolygon2::rectangle(0.5 * (a + b), Vec2::new(length, BAR_WIDTH_M), d.y.atan2(d.x)).ok()
    }

    /// Whether the point `p` lies on the bar.
    pub fn covers(&self, p: Vec2) -> bool {
        self.polygon().is_some_and(|bar| bar.contains(p))
    }
}

/// The passage at the narrowest point of `path` from arc length `start` to `start +
/// LOOK_AHEAD_M`, closed at `time_s`. At each sample the free width across the path is measured
/// along the line from the nearest obstacle's nearest point through the sample, to the first
/// obstacle beyond it (at most [`MAX_BAR_M`] in all); the narrowest sample, the first of equals,
/// gives the bar. So a gap between two obstacles is closed from side to side, and a corner with
/// nothing across the path gets a bar of [`MAX_BAR_M`] only where no gap ahead is narrower.
/// `None` without obstacles or path ahead.
pub(crate) fn narrowest_ahead(
    path: &Polyline,
    start: f64,
    obstacles: &[ConvexPolygon2],
    time_s: f64,
) -> Option<BlockedPassage> {
    let end = (start + LOOK_AHEAD_M).min(path.length());
    // NaN (a non-finite start) and fewer than one sample both give none.
    let samples = ((end - start) / SAMPLE_M).floor();
    if samples.is_nan() || samples < 1.0 {
        return None;
    }
    let (from, to) = (1..=samples as usize)
        .filter_map(|k| across(path.at(start + k as f64 * SAMPLE_M).0, obstacles))
        .min_by(|a, b| (a.1 - a.0).norm().total_cmp(&(b.1 - b.0).norm()))?;
    Some(BlockedPassage { from: [from.x, from.y], to: [to.x, to.y], since_s: time_s })
}

/// The line across the path at `p`: from the nearest obstacle's nearest point through `p` to
/// the first other obstacle beyond it, or [`MAX_BAR_M`] long. `None` without obstacles or with
/// `p` on one.
fn across(p: Vec2, obstacles: &[ConvexPolygon2]) -> Option<(Vec2, Vec2)> {
    let at = Vector::new(p.x, p.y);
    let (i, nearest) = obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| (i, o.shape().distance_to_local_point(at, true)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let foot = obstacles.get(i)?.shape().project_local_point(at, true).point;
    let from = Vec2::new(foot.x, foot.y);
    let direction = (p - from).try_normalize(1e-9)?;
    let ray = Ray::new(at, Vector::new(direction.x, direction.y));
    let reach = (MAX_BAR_M - nearest).max(0.0);
    let far = obstacles
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != i)
        .filter_map(|(_, o)| o.shape().cast_local_ray(&ray, reach, true))
        .fold(reach, f64::min);
    Some((from, p + direction * far))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn north() -> ConvexPolygon2 {
        ConvexPolygon2::rectangle(Vec2::new(5.0, 7.175), Vec2::new(0.3, 3.65), 0.0).unwrap()
    }

    #[test]
    fn the_bar_closes_the_gap_from_side_to_side() {
        // A wall across x = 5 with a 0.7 m gap at y in [4.65, 5.35].
        let south = ConvexPolygon2::rectangle(Vec2::new(5.0, 2.825), Vec2::new(0.3, 3.65), 0.0).unwrap();
        let path = Polyline::new(&[Vec2::new(3.0, 5.1), Vec2::new(9.0, 5.1)]);
        let b = narrowest_ahead(&path, 1.0, &[north(), south.clone()], 2.5).unwrap();
        assert!((b.from[0] - 5.0).abs() <= 0.15 + 1e-9 && (b.from[1] - 5.35).abs() < 1e-9, "{b:?}");
        assert!((b.to[0] - b.from[0]).abs() < 1e-9 && (b.to[1] - 4.65).abs() < 1e-9, "{b:?}");
        assert_eq!(b.since_s, 2.5);
        let bar = b.polygon().unwrap();
        assert!(bar.contains(Vec2::new(b.from[0], 5.0)) && b.covers(Vec2::new(b.from[0], 5.36)));
        assert!(!b.covers(Vec2::new(3.0, 5.1)));
        // Alone, the north block's corner gets a bar of MAX_BAR_M down from it.
        let c = narrowest_ahead(&path, 1.0, &[north()], 0.0).unwrap();
        let length = (Vec2::new(c.to[0], c.to[1]) - Vec2::new(c.from[0], c.from[1])).norm();
        assert!((length - MAX_BAR_M).abs() < 1e-9, "{c:?}");
        // No obstacle, or no path left ahead: nothing to close.
        assert!(narrowest_ahead(&path, 1.0, &[], 0.0).is_none());
        assert!(narrowest_ahead(&path, 6.0, &[north()], 0.0).is_none());
    }
}
