//! Sutherland-Hodgman clipping of a polygon by half-planes and boxes.

use super::Vec2;

/// Which crossing points a clip by a half-plane adds for an edge with one end exactly on the
/// clipping line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossing {
    /// Only an edge with its ends strictly on both sides adds its crossing point: a vertex on the
    /// line is kept once (the shadow regions of `fit`, which cut through their own vertices).
    Strict,
    /// An edge from inside (the line included) to strictly outside, or back, adds its crossing
    /// point: a vertex on the line next to an outside one appears twice (the classic
    /// Sutherland-Hodgman pass the figures draw with).
    Inclusive,
}

/// One Sutherland-Hodgman pass: the part of polygon `poly` (in order, convex or simple) where
/// `f(z) = normal . z - offset <= 0`. Every vertex with `f <= 0` is kept, and each edge `(p, q)`
/// that crosses the line (as `crossing` says) adds `p + (q - p) f(p) / (f(p) - f(q))`.
pub fn clip_half_plane(poly: &[Vec2], normal: Vec2, offset: f64, crossing: Crossing) -> Vec<Vec2> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for (i, &p) in poly.iter().enumerate() {
        let q = poly[(i + 1) % poly.len()];
        let (fp, fq) = (normal.dot(&p) - offset, normal.dot(&q) - offset);
        if fp <= 0.0 {
            out.push(p);
        }
        let crosses = match crossing {
            Crossing::Strict => (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0),
            Crossing::Inclusive => (fp <= 0.0) != (fq <= 0.0),
        };
        if crosses {
            out.push(p + (q - p) * (fp / (fp - fq)));
        }
    }
    out
}

/// The part of polygon `poly` inside the box `[x0, x1] x [y0, y1]` (boundary included): four
/// [`clip_half_plane`] passes, `x >= x0`, `x <= x1`, `y >= y0`, `y <= y1`, in that order.
pub fn clip_to_box(poly: &[Vec2], (x0, x1, y0, y1): (f64, f64, f64, f64), crossing: Crossing) -> Vec<Vec2> {
    let sides = [
        (Vec2::new(-1.0, 0.0), -x0),
        (Vec2::new(1.0, 0.0), x1),
        (Vec2::new(0.0, -1.0), -y0),
        (Vec2::new(0.0, 1.0), y1),
    ];
    sides.into_iter().fold(poly.to_vec(), |p, (normal, offset)| clip_half_plane(&p, normal, offset, crossing))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn half_plane_clip_keeps_the_inside_and_its_crossings() {
        let square = [v(0., 0.), v(2., 0.), v(2., 2.), v(0., 2.)];
        let left = clip_half_plane(&square, v(1., 0.), 1.0, Crossing::Strict);
        assert_eq!(left, vec![v(0., 0.), v(1., 0.), v(1., 2.), v(0., 2.)]);
        assert_eq!(clip_half_plane(&square, v(1., 0.), 1.0, Crossing::Inclusive), left);
        // A vertex exactly on the line, its neighbour outside: kept once, or twice when inclusive.
        let triangle = [v(0., 0.), v(1., 0.), v(0., 1.)];
        assert_eq!(clip_half_plane(&triangle, v(1., 0.), 0.0, Crossing::Strict), vec![v(0., 0.), v(0., 1.)]);
        assert_eq!(
            clip_half_plane(&triangle, v(1., 0.), 0.0, Crossing::Inclusive),
            vec![v(0., 0.), v(0., 0.), v(0., 1.), v(0., 1.)]
        );
        assert!(clip_half_plane(&square, v(-1., 0.), -3.0, Crossing::Strict).is_empty());
        let boxed = clip_to_box(&[v(-1., -1.), v(3., -1.), v(3., 3.), v(-1., 3.)], (0., 2., 0., 2.), Crossing::Strict);
        assert_eq!(boxed.len(), 4);
        assert!(boxed.iter().all(|p| (0.0..=2.0).contains(&p.x) && (0.0..=2.0).contains(&p.y)));
    }
}
