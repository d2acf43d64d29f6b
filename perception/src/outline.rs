//! Whether a cluster's returns lie where its track's returns lay a few scans ago: the test that
//! tells a static object seen from a moving robot from a mover.
//!
//! A box or rack seen from a robot that drives past shows a different part of its outline each
//! scan, so its cluster's centroid slides along the face and the tracker's velocity says it
//! moves. Its returns, though, stay on the surface they lay on: a return of this scan lies
//! within the noise of the polyline through the returns of an earlier scan (consecutive returns
//! joined when they are closer than [`JOIN_M`]). A mover's returns lie off it by what it moved.
//! The comparison is with the outline [`LOOK_BACK`] associations back (0.6 s at 5 Hz), so a slow
//! mover has moved well beyond the noise; a cluster is still when at least [`STILL_SHARE`] of
//! its returns lie on that outline (the rest: surface that came into view).

use parry2d_f64::math::Vector;

/// Associations back that a cluster is compared with.
pub const LOOK_BACK: usize = 3;
/// Share of a cluster's returns on the earlier outline from which it is still.
pub const STILL_SHARE: f64 = 0.6;
/// Consecutive returns closer than this are one piece of outline, metres.
pub const JOIN_M: f64 = 0.3;

/// Whether `points` lie on the outline drawn by `earlier` (in scan order), to within
/// `tolerance`: at least [`STILL_SHARE`] of them.
pub fn on_outline(points: &[Vector], earlier: &[Vector], tolerance: f64) -> bool {
    if points.is_empty() || earlier.is_empty() {
        return false;
    }
    let near = points.iter().filter(|p| distance_to_outline(**p, earlier) <= tolerance).count();
    near as f64 >= STILL_SHARE * points.len() as f64
}

/// Distance from `p` to the polyline through `outline` (segments longer than [`JOIN_M`] left out,
/// the points themselves always in).
fn distance_to_outline(p: Vector, outline: &[Vector]) -> f64 {
    let points = outline.iter().map(|q| (p - *q).length());
    let segments = outline.windows(2).filter(|w| (w[1] - w[0]).length() <= JOIN_M).map(|w| {
        let (a, d) = (w[0], w[1] - w[0]);
        let t = ((p - a).dot(d) / d.length_squared().max(1e-18)).clamp(0.0, 1.0);
        (p - (a + d * t)).length()
    });
    points.chain(segments).fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_face_seen_again_is_still_and_a_face_that_moved_is_not() {
        let face: Vec<Vector> = (0..20).map(|k| Vector::new(3.0, k as f64 * 0.05)).collect();
        // Seen again between the old returns, half of it new surface beyond.
        let again: Vec<Vector> = (0..20).map(|k| Vector::new(3.0, 0.5 + k as f64 * 0.05 + 0.025)).collect();
        assert!(!on_outline(&again, &face, 0.05), "only half is on the old outline");
        let mostly: Vec<Vector> = (0..20).map(|k| Vector::new(3.01, 0.2 + k as f64 * 0.05 + 0.025)).collect();
        assert!(on_outline(&mostly, &face, 0.05));
        // The same face 0.18 m nearer (a cart at 0.3 m/s, 0.6 s later): not still.
        let moved: Vec<Vector> = face.iter().map(|p| *p - Vector::new(0.18, 0.0)).collect();
        assert!(!on_outline(&moved, &face, 0.05));
        assert!(!on_outline(&[], &face, 0.05) && !on_outline(&face, &[], 0.05));
    }
}
