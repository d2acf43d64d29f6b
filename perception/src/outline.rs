//! Whether a cluster's returns lie where its track's returns lay a while ago: the test that
//! tells a static object seen from a moving robot from a mover.
//!
//! A box or rack seen from a robot that drives past shows a different part of its outline each
//! scan, so its cluster's centroid slides along the face and the tracker's velocity says it
//! moves. Its returns, though, stay on the surface they lay on: a return of this scan lies
//! within the noise of the polyline through the returns of an earlier scan (consecutive returns
//! joined when they are closer than [`JOIN_M`]). A mover's returns lie off it by what it moved.
//!
//! The earlier scan is the newest at least [`LOOK_BACK_S`] old, whatever the scan rate, so a
//! slow mover has moved well beyond the noise. Standing still is weighed against motion: the
//! translation that lays the returns best on the earlier outline is fitted, from the one the
//! track's velocity predicts ([`refined`]), and a cluster is still when at least
//! [`STILL_SHARE`] of its returns lie on the earlier outline unmoved (the rest: surface that
//! came into view) and no fewer lie there than on it moved by the fitted shift. The second
//! condition is for a mover that slides along its own face (a forklift passing side-on): most
//! of its face lies on the old face's line either way, but only its motion puts the face's
//! leading end where it is. A static box whose centroid slides has its corners where they
//! were, which no shift explains better; a tie is still. The fitted shift is also a measure
//! of the track's velocity that the centroid is not: it is of the surface, not of the part in
//! view (`tracker.rs` uses it so).

use nalgebra::{Matrix2, Vector2};
use parry2d_f64::math::Vector;

use crate::outline_grid::OutlineGrid;

/// Age of the earlier outline a cluster is compared with, at least, seconds.
pub const LOOK_BACK_S: f64 = 0.6;
/// Share of a cluster's returns on the earlier outline from which it can be still.
pub const STILL_SHARE: f64 = 0.6;
/// Consecutive returns closer than this are one piece of outline, metres.
pub const JOIN_M: f64 = 0.3;

/// What a cluster's returns say against the earlier outline of its track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// At least [`STILL_SHARE`] of the returns lie on the earlier outline (within the
    /// tolerance), and no fewer than on it moved by the fitted shift.
    pub still: bool,
    /// The translation from the earlier outline that lays the returns best on it ([`refined`]
    /// from the track's own prediction), metres.
    pub shift: Vector,
    /// The fit's information about the shift: the sum of `u u^T` over the pairs in reach at the
    /// end, `u` each pair's unit residual direction (a face constrains its normal only).
    pub information: Matrix2<f64>,
}

/// Compares `points` with the outline drawn by `earlier` (in scan order), `predicted` being the
/// shift the track's velocity says; `None` when either is empty.
pub fn compare(points: &[Vector], earlier: &[Vector], predicted: Vector, tolerance: f64) -> Option<Comparison> {
    if points.is_empty() || earlier.is_empty() {
        return None;
    }
    let grid = OutlineGrid::new(earlier, JOIN_M, REACH_M.max(tolerance));
    let on = |offset: Vector| points.iter().filter(|p| grid.nearest_within(**p - offset, tolerance).is_some()).count();
    let (shift, information) = refined(points, &grid, predicted);
    let standing = on(Vector::ZERO);
    let still = standing as f64 >= STILL_SHARE * points.len() as f64 && standing >= on(shift);
    Some(Comparison { still, shift, information })
}

/// Whether `points` are still against `earlier` ([`compare`]).
#[cfg(test)]
fn still(points: &[Vector], earlier: &[Vector], predicted: Vector, tolerance: f64) -> bool {
    compare(points, earlier, predicted, tolerance).is_some_and(|c| c.still)
}

/// Pairs of a return and the earlier outline farther apart than this are left out of the
/// refinement, metres: a track's velocity is off by a few tenths of a m/s, over 0.6 s.
pub const REACH_M: f64 = 0.25;
/// Gauss-Newton steps of the refinement.
const REFINE_STEPS: usize = 8;

/// The translation that lays `points` best on `earlier` moved by it, from `start` (what the
/// track's velocity says), and the fit's information ([`Comparison::information`]): Gauss-Newton steps of point-to-outline least squares, each return
/// paired with its nearest point of the outline, pairs beyond [`REACH_M`] left out. A direction
/// that no pair constrains (a face sliding along itself, neither of its ends in reach) keeps
/// `start`'s component. Without it, a velocity 0.16 m/s off across a forklift's face put the
/// moved outline 0.1 m beside the face, and the forklift was found still.
fn refined(points: &[Vector], earlier: &OutlineGrid, start: Vector) -> (Vector, Matrix2<f64>) {
    let mut shift = start;
    let mut information = Matrix2::zeros();
    for _ in 0..REFINE_STEPS {
        let (mut h, mut g) = (Matrix2::zeros(), Vector2::zeros());
        for p in points {
            let moved = *p - shift;
            let Some(q) = earlier.nearest_within(moved, REACH_M) else { continue };
            let r = moved - q;
            let len = r.length();
            if len < 1e-12 {
                continue;
            }
            let u = Vector2::new(r.x, r.y) / len;
            h += u * u.transpose();
            g += u * len;
        }
        information = h;
        // A faint prior on the start keeps an unconstrained direction where it is.
        let Some(step) = (h + Matrix2::identity() * 1e-6).try_inverse().map(|inv| inv * g) else { break };
        shift += Vector::new(step.x, step.y);
        if step.norm() < 1e-4 {
            break;
        }
    }
    (shift, information)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn face(x: f64, y0: f64, n: usize) -> Vec<Vector> {
        (0..n).map(|k| Vector::new(x, y0 + k as f64 * 0.05)).collect()
    }

    #[test]
    fn a_face_seen_again_is_still_and_a_face_that_moved_is_not() {
        let old = face(3.0, 0.0, 20);
        // Seen again between the old returns, half of it new surface beyond.
        let again = face(3.0, 0.525, 20);
        assert!(!still(&again, &old, Vector::ZERO, 0.05), "only half is on the old outline");
        let between = face(3.01, 0.025, 19);
        assert!(still(&between, &old, Vector::ZERO, 0.05));
        // The face again with a new face come into view at its end (an L: a box the robot
        // drives round): most of it on the old outline, and no shift lays it better.
        let corner = Vector::new(3.0, 0.95);
        let l: Vec<Vector> =
            old.iter().copied().chain((1..9).map(|k| corner + Vector::new(k as f64 * 0.05, 0.0))).collect();
        assert!(still(&l, &old, Vector::ZERO, 0.05));
        assert!(still(&l, &old, Vector::new(0.05, 0.1), 0.05), "from a sliding centroid's velocity too");
        // The same face 0.18 m nearer (a cart at 0.3 m/s, 0.6 s later): not still.
        let moved: Vec<Vector> = old.iter().map(|p| *p - Vector::new(0.18, 0.0)).collect();
        assert!(!still(&moved, &old, Vector::new(-0.18, 0.0), 0.05));
        assert!(!still(&[], &old, Vector::ZERO, 0.05) && !still(&old, &[], Vector::ZERO, 0.05));
    }

    /// A 1 m face sliding 0.3 m along itself: 70 % of it on the old face's line, but all of it on
    /// the old face moved by the track's velocity: it moves. The same face standing while its
    /// centroid's velocity says it slides: still.
    #[test]
    fn a_face_sliding_along_itself_moves_and_a_face_standing_is_still() {
        let old = face(3.0, 0.0, 21);
        let slid = face(3.0, 0.3, 21);
        let shift = Vector::new(0.0, 0.3);
        assert!(!still(&slid, &old, shift, 0.05));
        assert!(still(&old, &old, shift, 0.05), "its corners stay: standing explains it better");
        assert!(still(&old, &old, Vector::ZERO, 0.05), "a tie is still");
        // The track's velocity 0.16 m/s off across the face (0.1 m over 0.6 s): it still moves.
        assert!(!still(&slid, &old, Vector::new(-0.1, 0.3), 0.05));
        assert!(still(&old, &old, Vector::new(-0.1, 0.3), 0.05));
    }
}
