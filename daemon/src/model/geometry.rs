//! Convex polygons: validation, H-representation, inflation, and exact distances with parry.
//!
//! A polygon is stored counter-clockwise. Its H-representation `{z : H z <= h}` has unit-norm
//! rows, so that for the dual collision constraints `||H^T lambda||_2 <= 1` bounds a distance.

use cldnav_schema::validate::{check_convex, PolygonIssue};
use nalgebra::Vector2;
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query;
use parry2d_f64::shape::ConvexPolygon;
use thiserror::Error;

/// A 2-D point or vector in metres.
pub type Vec2 = Vector2<f64>;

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
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "Vec<Vec2>", into = "Vec<Vec2>")]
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
        let area2: f64 = (0..n).map(|i| vertices[i].perp(&vertices[(i + 1) % n])).sum();
        let mut verts: Vec<Vec2> = vertices.to_vec();
        if area2 < 0.0 {
            verts.reverse();
        }
        let mut normals = Vec::with_capacity(n);
        let mut offsets = Vec::with_capacity(n);
        for i in 0..n {
            let e = verts[(i + 1) % n] - verts[i];
            let normal = Vec2::new(e.y, -e.x) / e.norm();
            offsets.push(normal.dot(&verts[i]));
            normals.push(normal);
        }
        let points: Vec<Vector> = verts.iter().map(|v| Vector::new(v.x, v.y)).collect();
        let shape = ConvexPolygon::from_convex_polyline_unmodified(points).ok_or(PolygonError::Degenerate(0))?;
        Ok(Self { vertices: verts, normals, offsets, shape })
    }

    /// Axis-aligned rectangle centred at `center` with the given full sizes, rotated by `angle`.
    pub fn rectangle(center: Vec2, size: Vec2, angle: f64) -> Result<Self, PolygonError> {
        let (hx, hy) = (size.x / 2.0, size.y / 2.0);
        let (c, s) = (angle.cos(), angle.sin());
        let corners =
            [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)].map(|(x, y)| center + Vec2::new(c * x - s * y, s * x + c * y));
        Self::new(&corners)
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

    /// The polygon moved by `offset`.
    pub fn translated(&self, offset: Vec2) -> Self {
        let verts: Vec<Vec2> = self.vertices.iter().map(|v| v + offset).collect();
        Self::new(&verts).expect("a translated valid polygon stays valid")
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
        Self::new(&verts).expect("inflating a valid convex polygon keeps it valid")
    }
}

/// A planar pose: position and heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose2 {
    /// Position in metres.
    pub p: Vec2,
    /// Heading in radians.
    pub theta: f64,
}

impl Pose2 {
    /// Builds a pose from coordinates.
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { p: Vec2::new(x, y), theta }
    }

    /// `R(theta) z + p`: a body-frame point in the world frame.
    pub fn apply(&self, z: Vec2) -> Vec2 {
        let (s, c) = self.theta.sin_cos();
        self.p + Vec2::new(c * z.x - s * z.y, s * z.x + c * z.y)
    }

    fn parry(&self) -> Pose {
        Pose::new(Vector::new(self.p.x, self.p.y), self.theta)
    }
}

/// The exact separation between the footprint at a pose and an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// Signed distance in metres: positive apart, negative the penetration depth.
    pub distance: f64,
    /// Unit normal pointing from the obstacle towards the robot (the separating direction).
    pub normal: Vec2,
}

/// Signed distance from `footprint` placed at `pose` to `obstacle` (world frame), with the
/// separating direction, computed by parry on the true shapes.
pub fn separation(footprint: &ConvexPolygon2, pose: Pose2, obstacle: &ConvexPolygon2) -> Separation {
    let identity = Pose::new(Vector::new(0.0, 0.0), 0.0);
    let contact = query::contact(&pose.parry(), footprint.shape(), &identity, obstacle.shape(), f64::MAX)
        .expect("convex polygon pairs are supported by parry")
        .expect("a contact always exists with an unbounded prediction");
    // normal1 is the robot's outward normal at its witness point (towards the obstacle).
    let normal = -Vec2::new(contact.normal1.x, contact.normal1.y);
    Separation { distance: contact.dist, normal }
}

/// Exact unsigned distance (0 when touching or overlapping) between the footprint at `pose` and
/// `obstacle`, from parry's distance query.
pub fn distance(footprint: &ConvexPolygon2, pose: Pose2, obstacle: &ConvexPolygon2) -> f64 {
    let identity = Pose::new(Vector::new(0.0, 0.0), 0.0);
    query::distance(&pose.parry(), footprint.shape(), &identity, obstacle.shape())
        .expect("convex polygon pairs are supported by parry")
        .distance
}

/// Whether the open segment from `a` to `b` passes through the interior of `poly`
/// (touching the boundary does not count). Separating-axis test on the polygon's edges and the
/// segment's normal.
pub fn segment_crosses(poly: &ConvexPolygon2, a: Vec2, b: Vec2) -> bool {
    const EPS: f64 = 1e-9;
    for (n, h) in poly.normals().iter().zip(poly.offsets()) {
        if n.dot(&a) >= h - EPS && n.dot(&b) >= h - EPS {
            return false;
        }
    }
    let d = b - a;
    if d.norm() > 0.0 {
        let m = Vec2::new(-d.y, d.x) / d.norm();
        let c = m.dot(&a);
        let (lo, hi) = poly
            .vertices()
            .iter()
            .map(|v| m.dot(v) - c)
            .fold((f64::MAX, f64::MIN), |(lo, hi), s| (lo.min(s), hi.max(s)));
        if lo >= -EPS || hi <= EPS {
            return false;
        }
    }
    true
}

/// Whether point `p` lies inside the simple (possibly non-convex) polygon `vertices`
/// (even-odd ray casting).
pub fn point_in_simple_polygon(vertices: &[Vec2], p: Vec2) -> bool {
    let n = vertices.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[j]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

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
    fn distance_matches_closed_form_for_boxes() {
        let robot = ConvexPolygon2::rectangle(v(0., 0.), v(1., 1.), 0.0).unwrap();
        let obstacle = ConvexPolygon2::rectangle(v(3., 0.), v(1., 2.), 0.0).unwrap();
        let sep = separation(&robot, Pose2::new(0., 0., 0.), &obstacle);
        assert!((sep.distance - 2.0).abs() < 1e-9);
        assert!((sep.normal - v(-1., 0.)).norm() < 1e-9);
        // Rotated by 45 degrees the robot's corner reaches sqrt(2)/2 instead of 1/2.
        let d = distance(&robot, Pose2::new(0., 0., std::f64::consts::FRAC_PI_4), &obstacle);
        assert!((d - (2.5 - std::f64::consts::SQRT_2 / 2.0)).abs() < 1e-9);
        let pen = separation(&robot, Pose2::new(2.3, 0., 0.), &obstacle);
        assert!((pen.distance + 0.3).abs() < 1e-9, "penetration is negative: {}", pen.distance);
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

    #[test]
    fn segment_crossing() {
        let p = ConvexPolygon2::rectangle(v(0., 0.), v(2., 2.), 0.0).unwrap();
        assert!(segment_crosses(&p, v(-2., 0.), v(2., 0.)));
        assert!(!segment_crosses(&p, v(-2., 1.), v(2., 1.)), "an edge-touching segment does not cross");
        assert!(!segment_crosses(&p, v(-2., 3.), v(3., 2.)));
        assert!(!segment_crosses(&p, v(-1., -1.), v(1., -1.)));
        assert!(segment_crosses(&p, v(-1., -1.), v(1., 1.)), "a diagonal crosses");
    }

    #[test]
    fn simple_polygon_membership() {
        let l_shape = [v(0., 0.), v(2., 0.), v(2., 1.), v(1., 1.), v(1., 2.), v(0., 2.)];
        assert!(point_in_simple_polygon(&l_shape, v(0.5, 1.5)));
        assert!(!point_in_simple_polygon(&l_shape, v(1.5, 1.5)));
    }
}
