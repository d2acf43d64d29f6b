//! [`ConvexPolygon2`]: validation, construction (rectangles, regular polygons, hulls), the
//! H-representation, and the derived polygons (moved, turned, inflated).

// The named exception to the model's floor: the wire's polygon check, shared so schema and daemon agree.
use cldnav_schema::validate::{check_convex, PolygonIssue};
use parry2d_f64::math::Vector;
use parry2d_f64::shape::ConvexPolygon;
use thiserror::Error;

use super::Vec2;

/// Why a list of vertices is not a usable convex polygon.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PolygonError {
    /// Fewer than three vertices.
    #[error("a polygon needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    /// A coordinate is NaN or infinite.
    #[error("vertex {0} is not a finite number")]
    NotFinite(usize),
    /// Zero (or almost zero) area, repeated vertices, or collinear edges.
    #[error("polygon is degenerate (zero area, repeated or collinear vertices near vertex {0})")]
    Degenerate(usize),
    /// The boundary turns both ways or crosses itself.
    #[error("polygon is not convex (turn direction changes at vertex {0})")]
    NotConvex(usize),
}

/// A convex polygon with counter-clockwise vertices and its unit-row H-representation.
/// Serialized as its vertex list; deserialization validates and rebuilds the rest.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(try_from = "Vec<Vec2>", into = "Vec<Vec2>")]
#[schemars(with = "Vec<[f64; 2]>", extend("minItems" = 3))] // nalgebra writes a vector as [x, y]
pub struct ConvexPolygon2 {
    vertices: Vec<Vec2>,
    normals: Vec<Vec2>,
    offsets: Vec<f64>,
    shape: ConvexPolygon,
}

impl From<ConvexPolygon2> for Vec<Vec2> {
    fn from(p: ConvexPolygon2) -> Self {
        p.vertices
    }
}

impl TryFrom<Vec<Vec2>> for ConvexPolygon2 {
    type Error = PolygonError;
    fn try_from(v: Vec<Vec2>) -> Result<Self, PolygonError> {
        ConvexPolygon2::new(&v)
    }
}

impl ConvexPolygon2 {
    /// Validates `vertices` (either orientation) and builds the polygon.
    ///
    /// Refuses non-finite coordinates, fewer than three vertices, repeated or collinear
    /// vertices, zero area and non-convex or self-crossing boundaries.
    pub fn new(vertices: &[Vec2]) -> Result<Self, PolygonError> {
        let n = vertices.len();
        if n < 3 {
            return Err(PolygonError::TooFewVertices(n));
        }
        if let Some(i) = vertices.iter().position(|v| !v.x.is_finite() || !v.y.is_finite()) {
            return Err(PolygonError::NotFinite(i));
        }
        // The wire schema holds the one convexity check (the daemon validates incoming samples
        // with it too).
        let raw: Vec<[f64; 2]> = vertices.iter().map(|v| [v.x, v.y]).collect();
        check_convex(&raw).map_err(|issue| match issue {
            PolygonIssue::Degenerate(i) => PolygonError::Degenerate(i),
            PolygonIssue::NotConvex(i) => PolygonError::NotConvex(i),
        })?;
        Self::assemble(vertices)
    }

    /// Builds the H-representation and the parry shape of vertices known to be convex (validated
    /// input, or a polygon derived from one by a convexity-preserving map): only what the
    /// representation itself needs is checked (at least three finite vertices, every edge of
    /// non-zero length, non-zero area). The derived polygons (translated, inflated, the disc
    /// polygon) come through here rather than through [`check_convex`], whose tolerances are
    /// input validation and may refuse a tiny but exact polygon (issue 13, finding 2).
    fn assemble(vertices: &[Vec2]) -> Result<Self, PolygonError> {
        let n = vertices.len();
        if n < 3 {
            return Err(PolygonError::TooFewVertices(n));
        }
        if let Some(i) = vertices.iter().position(|v| !v.x.is_finite() || !v.y.is_finite()) {
            return Err(PolygonError::NotFinite(i));
        }
        // Relative to the first vertex, as the wire's check sums it: far from the origin the
        // absolute cross products of a tiny polygon cancel to nothing, or to the wrong sign.
        let origin = vertices[0];
        let area2: f64 = (0..n).map(|i| (vertices[i] - origin).perp(&(vertices[(i + 1) % n] - origin))).sum();
        if !area2.is_finite() || area2 == 0.0 {
            return Err(PolygonError::Degenerate(0));
        }
        let mut verts: Vec<Vec2> = vertices.to_vec();
        if area2 < 0.0 {
            verts.reverse();
        }
        let mut normals = Vec::with_capacity(n);
        let mut offsets = Vec::with_capacity(n);
        for i in 0..n {
            let e = verts[(i + 1) % n] - verts[i];
            let normal = Vec2::new(e.y, -e.x) / e.norm();
            if !normal.x.is_finite() || !normal.y.is_finite() {
                return Err(PolygonError::Degenerate(i));
            }
            offsets.push(normal.dot(&verts[i]));
            normals.push(normal);
        }
        let points: Vec<Vector> = verts.iter().map(|v| Vector::new(v.x, v.y)).collect();
        let shape = ConvexPolygon::from_convex_polyline_unmodified(points).ok_or(PolygonError::Degenerate(0))?;
        Ok(Self { vertices: verts, normals, offsets, shape })
    }

    /// The axis-aligned box `[lo, hi]` widened by `r` on every side, as a polygon; `None` when it
    /// cannot be represented (zero extent, or numbers beyond `f64`).
    fn bounding_box(lo: Vec2, hi: Vec2, r: f64) -> Option<Self> {
        let (lo, hi) = (lo - Vec2::new(r, r), hi + Vec2::new(r, r));
        Self::assemble(&[lo, Vec2::new(hi.x, lo.y), hi, Vec2::new(lo.x, hi.y)]).ok()
    }

    /// The smallest and largest coordinates of the vertices.
    fn extent(&self) -> (Vec2, Vec2) {
        let lo = self.vertices.iter().fold(Vec2::repeat(f64::INFINITY), |a, v| a.inf(v));
        let hi = self.vertices.iter().fold(Vec2::repeat(f64::NEG_INFINITY), |a, v| a.sup(v));
        (lo, hi)
    }

    /// Axis-aligned rectangle centred at `center` with the given full sizes, rotated by `angle`.
    pub fn rectangle(center: Vec2, size: Vec2, angle: f64) -> Result<Self, PolygonError> {
        let (hx, hy) = (size.x / 2.0, size.y / 2.0);
        let (c, s) = (angle.cos(), angle.sin());
        let corners =
            [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)].map(|(x, y)| center + Vec2::new(c * x - s * y, s * x + c * y));
        Self::new(&corners)
    }

    /// The regular polygon with `sides` vertices on the circle of radius `circumradius` about
    /// `center`, the first at angle 0. Refused when it cannot be represented (fewer than three
    /// sides, a radius that is not positive and finite, or one too small against `center` for
    /// the vertices to differ in `f64`); the input-validation tolerances of [`Self::new`] do not
    /// apply (it is convex by construction, however small).
    pub fn regular(center: Vec2, circumradius: f64, sides: usize) -> Result<Self, PolygonError> {
        if !(circumradius.is_finite() && circumradius > 0.0) {
            return Err(PolygonError::Degenerate(0));
        }
        let pts: Vec<Vec2> = (0..sides)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / sides as f64;
                center + Vec2::new(a.cos(), a.sin()) * circumradius
            })
            .collect();
        Self::assemble(&pts)
    }

    /// Counter-clockwise vertices.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// Unit outward normals `H_i` of the edges (edge i runs from vertex i to vertex i+1).
    pub fn normals(&self) -> &[Vec2] {
        &self.normals
    }

    /// Offsets `h_i = H_i . v_i`, so that the polygon is `{z : H z <= h}`.
    pub fn offsets(&self) -> &[f64] {
        &self.offsets
    }

    /// The parry shape, in the polygon's own frame.
    pub fn shape(&self) -> &ConvexPolygon {
        &self.shape
    }

    /// `max_i ||v_i - c||`: the radius of the smallest disc about `c` that holds the polygon.
    pub fn radius_about(&self, c: Vec2) -> f64 {
        self.vertices.iter().map(|v| (v - c).norm()).fold(0.0, f64::max)
    }

    /// Vertex average (inside the polygon because it is convex).
    pub fn centroid(&self) -> Vec2 {
        self.vertices.iter().sum::<Vec2>() / self.vertices.len() as f64
    }

    /// Whether `p` lies in the closed polygon: `H p <= h`.
    pub fn contains(&self, p: Vec2) -> bool {
        self.normals.iter().zip(&self.offsets).all(|(n, h)| n.dot(&p) <= *h + 1e-12)
    }

    /// The polygon moved by `offset`. Translation keeps the shape; should rounding at large
    /// coordinates collapse an edge, the result is the polygon's bounding box moved by `offset`
    /// (it contains the moved polygon), and where even that cannot be represented (an offset
    /// beyond `f64`), the polygon itself.
    pub fn translated(&self, offset: Vec2) -> Self {
        let verts: Vec<Vec2> = self.vertices.iter().map(|v| v + offset).collect();
        Self::assemble(&verts).ok().unwrap_or_else(|| {
            let (lo, hi) = self.extent();
            Self::bounding_box(lo + offset, hi + offset, 0.0).unwrap_or_else(|| self.clone())
        })
    }

    /// The convex hull of `points` (Andrew's monotone chain; collinear points dropped); `None`
    /// when the points span no area or are not finite.
    pub fn hull(points: &[Vec2]) -> Option<Self> {
        let mut pts: Vec<Vec2> = points.iter().copied().filter(|p| p.x.is_finite() && p.y.is_finite()).collect();
        pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        pts.dedup();
        if pts.len() < 3 {
            return None;
        }
        let turn = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp(&(b - o));
        let mut lower: Vec<Vec2> = Vec::with_capacity(pts.len());
        for p in &pts {
            while lower.len() >= 2 && turn(lower[lower.len() - 2], lower[lower.len() - 1], *p) <= 0.0 {
                lower.pop();
            }
            lower.push(*p);
        }
        let mut upper: Vec<Vec2> = Vec::with_capacity(pts.len());
        for p in pts.iter().rev() {
            while upper.len() >= 2 && turn(upper[upper.len() - 2], upper[upper.len() - 1], *p) <= 0.0 {
                upper.pop();
            }
            upper.push(*p);
        }
        lower.pop();
        upper.pop();
        lower.extend(upper);
        Self::assemble(&lower).ok()
    }

    /// The polygon turned by `angle` (radians, counter-clockwise) about `center`. Rotation keeps
    /// the shape; should rounding collapse an edge, the result is the bounding box of the turned
    /// vertices (it contains the turned polygon), and where even that cannot be represented, the
    /// polygon itself.
    pub fn rotated_about(&self, center: Vec2, angle: f64) -> Self {
        let (c, s) = (angle.cos(), angle.sin());
        let verts: Vec<Vec2> = self
            .vertices
            .iter()
            .map(|v| {
                let d = v - center;
                center + Vec2::new(c * d.x - s * d.y, s * d.x + c * d.y)
            })
            .collect();
        Self::assemble(&verts).ok().unwrap_or_else(|| {
            let lo = verts.iter().fold(Vec2::repeat(f64::INFINITY), |a, v| a.inf(v));
            let hi = verts.iter().fold(Vec2::repeat(f64::NEG_INFINITY), |a, v| a.sup(v));
            Self::bounding_box(lo, hi, 0.0).unwrap_or_else(|| self.clone())
        })
    }

    /// The polygon with every edge pushed outwards by `r`: a polygon that contains the
    /// Minkowski sum with the disc of radius `r` (edges moved by r, vertices on the bisectors).
    pub fn inflated(&self, r: f64) -> Self {
        let n = self.vertices.len();
        let verts: Vec<Vec2> = (0..n)
            .map(|i| {
                let (n0, n1) = (self.normals[(i + n - 1) % n], self.normals[i]);
                let bis = n0 + n1;
                // The vertex moves along the bisector by r / cos(half the exterior angle).
                let k = r * 2.0 / bis.norm_squared();
                self.vertices[i] + bis * k
            })
            .collect();
        // Pushing the edges of a convex polygon outwards keeps it convex; what can fail is the
        // arithmetic (a needle-sharp vertex moves out by r / cos of nearly a right angle, beyond
        // f64). The fallback is the bounding box widened by r, which also contains the Minkowski
        // sum; when r itself is not a usable number, the polygon itself.
        Self::assemble(&verts).ok().unwrap_or_else(|| {
            let (lo, hi) = self.extent();
            Self::bounding_box(lo, hi, r).unwrap_or_else(|| self.clone())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn refuses_bad_polygons() {
        assert_eq!(ConvexPolygon2::new(&[v(0., 0.), v(1., 0.)]).unwrap_err(), PolygonError::TooFewVertices(2));
        assert!(matches!(ConvexPolygon2::new(&[v(0., 0.), v(1., 0.), v(2., 0.)]), Err(PolygonError::Degenerate(_))));
        assert!(matches!(
            ConvexPolygon2::new(&[v(0., 0.), v(2., 0.), v(1., 0.5), v(2., 2.), v(0., 2.)]),
            Err(PolygonError::NotConvex(_))
        ));
        assert!(matches!(
            ConvexPolygon2::new(&[v(0., 0.), v(f64::NAN, 0.), v(0., 1.)]),
            Err(PolygonError::NotFinite(1))
        ));
        // A pentagram turns left everywhere but winds twice.
        let star: Vec<Vec2> = (0..5)
            .map(|i| {
                let a = i as f64 * 4.0 * std::f64::consts::PI / 5.0;
                v(a.cos(), a.sin())
            })
            .collect();
        assert!(matches!(ConvexPolygon2::new(&star), Err(PolygonError::NotConvex(_))));
    }

    #[test]
    fn h_representation_has_unit_rows_and_contains_vertices() {
        let p = ConvexPolygon2::new(&[v(0., 0.), v(0., 2.), v(3., 0.)]).unwrap(); // clockwise input
        for (n, h) in p.normals().iter().zip(p.offsets()) {
            assert!((n.norm() - 1.0).abs() < 1e-12);
            for q in p.vertices() {
                assert!(n.dot(q) <= h + 1e-12);
            }
        }
        assert!(p.contains(v(0.5, 0.5)));
        assert!(!p.contains(v(2.0, 2.0)));
    }

    #[test]
    fn inflation_moves_every_edge_by_r() {
        let p = ConvexPolygon2::new(&[v(0., 0.), v(4., 0.), v(0., 3.)]).unwrap();
        let q = p.inflated(0.5);
        for (i, n) in p.normals().iter().enumerate() {
            assert!((q.normals()[i] - n).norm() < 1e-12);
            assert!((q.offsets()[i] - p.offsets()[i] - 0.5).abs() < 1e-12);
        }
    }

    /// Polygons derived from a valid one (moved, inflated, its disc) exist however small it is:
    /// the disc 16-gon of a triangle of circumradius 0.4 mm was refused by the input check.
    #[test]
    fn derived_polygons_of_tiny_ones_exist() {
        use std::f64::consts::FRAC_PI_8;
        let c = v(12.0, 7.0);
        let tiny = ConvexPolygon2::new(&[0.0f64, 2.1, 4.2].map(|a| c + v(a.cos(), a.sin()) * 4e-4)).unwrap();
        let r = tiny.radius_about(tiny.centroid());
        let disc: Vec<Vec2> =
            (0..16).map(|i| c + v((i as f64 * FRAC_PI_8).cos(), (i as f64 * FRAC_PI_8).sin()) * r).collect();
        // The input check of the time refused this disc (the bug's cause); with tolerances
        // relative to the polygon's size (schema::validate) it accepts it now, and the derived
        // constructors below depend on neither.
        let _ = ConvexPolygon2::new(&disc);
        let regular = ConvexPolygon2::regular(tiny.centroid(), r / (std::f64::consts::PI / 16.0).cos(), 16).unwrap();
        assert_eq!(regular.vertices().len(), 16);
        assert!(tiny.vertices().iter().all(|p| regular.contains(*p)));
        let moved = tiny.translated(v(5e5, -5e5));
        assert!((moved.centroid() - tiny.centroid() - v(5e5, -5e5)).norm() < 1e-6);
        let inflated = tiny.inflated(0.5);
        assert!(inflated.contains(c + v(0.49, 0.0)) && inflated.contains(c - v(0.0, 0.49)));
        // A needle: its tip moves out by about r / sin(half its angle), far but finite.
        let needle = ConvexPolygon2::new(&[v(0.0, 0.0), v(10.0, 0.0), v(10.0, 1e-6)]).unwrap();
        let fat = needle.inflated(0.5);
        assert!(fat.vertices().iter().all(|p| p.x.is_finite() && p.y.is_finite()));
        assert!(fat.contains(v(-0.49, 0.0)) && fat.contains(v(10.49, 0.0)));
    }
}
