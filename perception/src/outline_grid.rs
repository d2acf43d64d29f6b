//! The earlier outline of a track as a polyline in a uniform grid: the nearest point of it to
//! a return, within a reach, without a pass over the whole outline. The still-or-moving test
//! (`outline.rs`) asks this for every return of a cluster, several times; over every segment it
//! cost 6-9 ms a scan unmapped (a rack's outline of a few hundred returns against a cluster of
//! as many).

use std::collections::HashMap;

use parry2d_f64::math::Vector;

/// The polyline through an outline's returns (consecutive returns closer than `join` joined,
/// every return also a piece of its own), each piece filed in the grid cells its bounding box
/// touches.
pub struct OutlineGrid {
    cell: f64,
    /// Each piece: its two ends (equal for a lone return).
    pieces: Vec<(Vector, Vector)>,
    cells: HashMap<(i64, i64), Vec<usize>>,
}

impl OutlineGrid {
    /// The grid of `outline` (in scan order), cells of `cell` metres: the largest reach asked.
    pub fn new(outline: &[Vector], join: f64, cell: f64) -> Self {
        let joined = outline.windows(2).filter(|w| (w[1] - w[0]).length() <= join).map(|w| (w[0], w[1]));
        let pieces: Vec<(Vector, Vector)> = outline.iter().map(|p| (*p, *p)).chain(joined).collect();
        let mut grid = Self { cell, pieces, cells: HashMap::new() };
        for (k, (a, b)) in grid.pieces.iter().enumerate() {
            let (lo, hi) = (grid.key(a.min(*b)), grid.key(a.max(*b)));
            for i in lo.0..=hi.0 {
                for j in lo.1..=hi.1 {
                    grid.cells.entry((i, j)).or_default().push(k);
                }
            }
        }
        grid
    }

    /// The point of the polyline nearest to `p` if it is within `reach`.
    pub fn nearest_within(&self, p: Vector, reach: f64) -> Option<Vector> {
        let (lo, hi) = (self.key(p - Vector::splat(reach)), self.key(p + Vector::splat(reach)));
        let mut best: Option<(f64, Vector)> = None;
        for i in lo.0..=hi.0 {
            for j in lo.1..=hi.1 {
                for k in self.cells.get(&(i, j)).into_iter().flatten() {
                    let (a, b) = self.pieces[*k];
                    let q = nearest_on_segment(p, a, b);
                    let d = (p - q).length();
                    if d <= reach && best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, q));
                    }
                }
            }
        }
        best.map(|(_, q)| q)
    }

    fn key(&self, p: Vector) -> (i64, i64) {
        ((p.x / self.cell).floor() as i64, (p.y / self.cell).floor() as i64)
    }
}

/// The point of segment `a b` nearest to `p`.
fn nearest_on_segment(p: Vector, a: Vector, b: Vector) -> Vector {
    let d = b - a;
    let t = ((p - a).dot(d) / d.length_squared().max(1e-18)).clamp(0.0, 1.0);
    a + d * t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the plain pass over every piece, on a noisy L of returns with a gap and queries
    /// everywhere around it: the same point whenever it is within reach, nothing otherwise.
    #[test]
    fn the_grid_finds_what_a_pass_over_every_piece_finds() {
        let mut outline: Vec<Vector> =
            (0..40).map(|k| Vector::new(1.0, k as f64 * 0.03 + 0.002 * (k % 3) as f64)).collect();
        outline.extend((0..20).map(|k| Vector::new(1.0 + k as f64 * 0.04, 1.9)));
        let grid = OutlineGrid::new(&outline, 0.3, 0.25);
        let brute = |p: Vector| {
            let segments = outline.windows(2).filter(|w| (w[1] - w[0]).length() <= 0.3).map(|w| (w[0], w[1]));
            outline
                .iter()
                .map(|q| (*q, *q))
                .chain(segments)
                .map(|(a, b)| nearest_on_segment(p, a, b))
                .min_by(|a, b| (p - *a).length().total_cmp(&(p - *b).length()))
        };
        for i in -10..40 {
            for j in -10..90 {
                let p = Vector::new(i as f64 * 0.05 + 0.013, j as f64 * 0.025 - 0.007);
                for reach in [0.05, 0.25] {
                    let expected = brute(p).filter(|q| (p - *q).length() <= reach);
                    let found = grid.nearest_within(p, reach);
                    match (expected, found) {
                        (None, None) => {}
                        (Some(e), Some(f)) => assert!(((p - e).length() - (p - f).length()).abs() < 1e-12, "{p:?}"),
                        other => panic!("{p:?} reach {reach}: {other:?}"),
                    }
                }
            }
        }
    }
}
