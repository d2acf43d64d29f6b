//! A cluster into convex pieces the planner can use.
//!
//! A cluster whose points lie within [`PerceptionSettings::blob_m`] of each other (a person, a
//! cart's corner, a pillar) is one piece: the hull of its points. A longer one (a wall, an L, a
//! rack's side) is split into straight runs by split-and-merge (iterative end-point fit: split
//! at the point farthest from the chord while it is farther than the split tolerance, then
//! merge neighbours whose joint run stays within it), each run its own piece, so a wall along
//! the path never becomes one hull across the path. Every piece is inflated by the scan's
//! range noise (`3 sigma`), conservatively: the inflated polygon contains every point within
//! that distance of the piece. A piece has at most the wire's 16 vertices: a hull of more than
//! 8 is thinned first and inflated further by what the thinning gave up.
//!
//! [`PerceptionSettings::blob_m`]: crate::PerceptionSettings::blob_m

use parry2d_f64::math::Vector;

/// Most hull vertices before inflation (inflation at most doubles them; the wire takes 16).
const MAX_HULL_VERTICES: usize = cldnav_schema::capacity::MAX_VERTICES / 2;

/// The convex pieces of one cluster's points (in scan order), each inflated by `inflation`,
/// counter-clockwise.
pub fn pieces(points: &[Vector], blob_m: f64, split_m: f64, inflation: f64) -> Vec<Vec<Vector>> {
    if points.is_empty() {
        return Vec::new();
    }
    let runs: Vec<std::ops::Range<usize>> = if width(points) <= blob_m {
        std::iter::once(0..points.len()).collect()
    } else {
        split_and_merge(points, split_m)
    };
    runs.into_iter().filter_map(|r| piece(&points[r], inflation)).collect()
}

/// The convex hull of `points` (parry's, which asserts two distinct points: fewer distinct
/// points are their own hull, duplicates dropped).
pub fn hull_of(points: &[Vector]) -> Vec<Vector> {
    let Some(first) = points.first() else { return Vec::new() };
    if points.iter().all(|p| p == first) {
        return vec![*first];
    }
    if points.len() < 3 {
        return points.to_vec();
    }
    parry2d_f64::transformation::convex_hull(points)
}

/// The widest extent of `points`: the largest distance between two of them (over their hull's
/// vertices).
pub fn width(points: &[Vector]) -> f64 {
    let hull = hull_of(points);
    let mut d: f64 = 0.0;
    for (i, a) in hull.iter().enumerate() {
        for b in &hull[i + 1..] {
            d = d.max((*a - *b).length());
        }
    }
    d
}

/// Runs of `points` (index ranges, neighbours sharing their end point) each within `tol` of its
/// chord.
fn split_and_merge(points: &[Vector], tol: f64) -> Vec<std::ops::Range<usize>> {
    let mut cuts = vec![0, points.len() - 1];
    let mut stack = vec![(0, points.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        if let Some((k, d)) = farthest(points, a, b) {
            if d > tol {
                cuts.push(k);
                stack.push((a, k));
                stack.push((k, b));
            }
        }
    }
    cuts.sort_unstable();
    cuts.dedup();
    // Merge: drop a cut whose two runs together stay within the tolerance.
    let mut k = 1;
    while k + 1 < cuts.len() {
        if farthest(points, cuts[k - 1], cuts[k + 1]).is_none_or(|(_, d)| d <= tol) {
            cuts.remove(k);
        } else {
            k += 1;
        }
    }
    cuts.windows(2).map(|w| w[0]..w[1] + 1).collect()
}

/// The point strictly between `a` and `b` farthest from the chord `a`-`b`, and its distance.
fn farthest(points: &[Vector], a: usize, b: usize) -> Option<(usize, f64)> {
    let (p, q) = (points[a], points[b]);
    let chord = q - p;
    let len = chord.length();
    (a + 1..b)
        .map(|k| {
            let v = points[k] - p;
            let d = if len > 0.0 { chord.perp_dot(v).abs() / len } else { v.length() };
            (k, d)
        })
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// The hull of `points` inflated by `inflation`, at most 16 vertices, counter-clockwise; a
/// degenerate hull (one point, or points on a line) becomes the rectangle round its segment.
fn piece(points: &[Vector], inflation: f64) -> Option<Vec<Vector>> {
    let mut hull = hull_of(points);
    if area2(&hull) < 0.0 {
        hull.reverse();
    }
    let thin = hull.len() < 3 || area2(&hull) <= 1e-9 * (1.0 + extent(&hull)).powi(2);
    if thin {
        return Some(segment_box(points, inflation.max(1e-3)));
    }
    let (thinned, lost) = thinned(hull, MAX_HULL_VERTICES);
    Some(inflated(&thinned, inflation + lost))
}

/// Twice the signed area (positive counter-clockwise).
fn area2(p: &[Vector]) -> f64 {
    let n = p.len();
    (0..n).map(|i| (p[i] - p[0]).perp_dot(p[(i + 1) % n] - p[0])).sum()
}

fn extent(p: &[Vector]) -> f64 {
    p.iter().map(|v| (*v - p[0]).length()).fold(0.0, f64::max)
}

/// The rectangle round the segment between the two points of `points` farthest apart, `r` on
/// every side (a square of side `2 r` round a single point).
fn segment_box(points: &[Vector], r: f64) -> Vec<Vector> {
    let (mut a, mut b) = (points[0], points[0]);
    for p in points {
        for q in points {
            if (*p - *q).length() > (a - b).length() {
                (a, b) = (*p, *q);
            }
        }
    }
    let d = (b - a).try_normalize().unwrap_or(Vector::new(1.0, 0.0));
    let n = Vector::new(-d.y, d.x);
    vec![a - d * r - n * r, b + d * r - n * r, b + d * r + n * r, a - d * r + n * r]
}

/// `hull` with vertices removed, the one whose removal loses least first, until at most `max`
/// remain, and how far the removed area reaches beyond the thinned polygon (the extra inflation
/// that keeps the result conservative).
fn thinned(mut hull: Vec<Vector>, max: usize) -> (Vec<Vector>, f64) {
    let mut lost: f64 = 0.0;
    while hull.len() > max {
        let n = hull.len();
        let height = |i: usize| {
            let (p, v, q) = (hull[(i + n - 1) % n], hull[i], hull[(i + 1) % n]);
            let chord = q - p;
            chord.perp_dot(v - p).abs() / chord.length().max(1e-12)
        };
        let Some((i, h)) = (0..n).map(|i| (i, height(i))).min_by(|a, b| a.1.total_cmp(&b.1)) else { break };
        lost = lost.max(h);
        hull.remove(i);
    }
    (hull, lost)
}

/// The counter-clockwise convex polygon `p` grown by `r`: each vertex's rounded corner
/// circumscribed by one segment (turns up to 90 degrees) or two.
fn inflated(p: &[Vector], r: f64) -> Vec<Vector> {
    let n = p.len();
    let normal = |a: Vector, b: Vector| {
        let d = (b - a).normalize();
        Vector::new(d.y, -d.x)
    };
    let mut out = Vec::with_capacity(2 * n);
    for i in 0..n {
        let (prev, v, next) = (p[(i + n - 1) % n], p[i], p[(i + 1) % n]);
        let (n1, n2) = (normal(prev, v), normal(v, next));
        let turn = n1.perp_dot(n2).atan2(n1.dot(n2)).max(0.0);
        let k = if turn <= std::f64::consts::FRAC_PI_2 { 1 } else { 2 };
        let half = turn / (2 * k) as f64;
        let start = n1.y.atan2(n1.x);
        for j in 0..k {
            let a = start + half * (2 * j + 1) as f64;
            out.push(v + Vector::new(a.cos(), a.sin()) * (r / half.cos()));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coincident_points_are_their_own_hull_not_a_panic() {
        let p = Vector::new(1.0, 2.0);
        assert_eq!(hull_of(&[p, p, p]), vec![p]);
        assert!(hull_of(&[]).is_empty());
        assert_eq!(hull_of(&[p, p, Vector::new(2.0, 2.0)]).len(), 2);
    }

    fn contains(poly: &[Vector], q: Vector) -> bool {
        let n = poly.len();
        (0..n).all(|i| (poly[(i + 1) % n] - poly[i]).perp_dot(q - poly[i]) >= -1e-12)
    }

    #[test]
    fn a_wall_along_the_path_is_thin_pieces_and_a_blob_is_one_hull() {
        // An L: 6 m along y = 1, then 3 m up x = 6, points every 5 cm.
        let mut l: Vec<Vector> = (0..=120).map(|k| Vector::new(k as f64 * 0.05, 1.0)).collect();
        l.extend((1..=60).map(|k| Vector::new(6.0, 1.0 + k as f64 * 0.05)));
        let p = pieces(&l, 1.0, 0.05, 0.03);
        assert_eq!(p.len(), 2, "{p:?}");
        // Neither piece reaches the path along y = 0.5 or 1.5 across the L's inside.
        for piece in &p {
            assert!(!contains(piece, Vector::new(3.0, 1.5)) && !contains(piece, Vector::new(3.0, 0.5)));
            assert!(piece.len() <= 16);
            assert!(
                cldnav_schema::validate::check_convex(&piece.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>()).is_ok()
            );
        }
        // Every point is inside a piece with the inflation to spare.
        for q in &l {
            assert!(p
                .iter()
                .any(|piece| contains(piece, *q + Vector::new(0.0, 0.029))
                    || contains(piece, *q + Vector::new(0.029, 0.0))));
        }
        // An arc of a 0.3 m person: one piece, round every point by the inflation.
        let arc: Vec<Vector> = (0..20)
            .map(|k| {
                let a = -1.2 + k as f64 * 0.12;
                Vector::new(5.0 - 0.3 * a.cos(), 0.3 * a.sin())
            })
            .collect();
        let p = pieces(&arc, 1.0, 0.05, 0.03);
        assert_eq!(p.len(), 1);
        for q in &arc {
            for d in [Vector::new(0.03, 0.0), Vector::new(-0.03, 0.0), Vector::new(0.0, 0.03), Vector::new(0.0, -0.03)]
            {
                assert!(contains(&p[0], *q + d * 0.999), "{q:?} + {d:?}");
            }
        }
    }

    #[test]
    fn one_point_or_a_line_of_points_is_a_box_round_it() {
        let p = pieces(&[Vector::new(1.0, 1.0)], 1.0, 0.05, 0.03);
        assert_eq!(p[0].len(), 4);
        assert!(contains(&p[0], Vector::new(1.029, 1.029)));
        let line: Vec<Vector> = (0..5).map(|k| Vector::new(2.0, k as f64 * 0.1)).collect();
        let p = pieces(&line, 1.0, 0.05, 0.03);
        assert!(contains(&p[0], Vector::new(2.029, 0.42)) && !contains(&p[0], Vector::new(2.1, 0.2)));
    }
}
