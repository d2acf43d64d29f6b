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
        let area2: f64 = (0..n).map(|i| vertices[i].perp(&vertices[(i + 1) % n])).sum();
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
///
/// Total: parry's contact query returns `None` when GJK reports an intersection and EPA then
/// fails, which happens on touching shapes (an obstacle edge flush with the footprint's edge,
/// issue 13 finding 1). Then, and on any answer that is not a finite number, the separating-axis
/// answer of [`separating_axis`] is used, capped at 0 because GJK said the shapes meet: touching
/// counts as contact at distance 0, overlap as its exact penetration depth. Its normal is the
/// edge normal of the axis of least overlap, which for convex polygons is the direction of the
/// shortest translation that separates them: the conservative choice for the collision rows (it
/// pushes the robot out the shortest way) and exact for the depth.
pub fn separation(footprint: &ConvexPolygon2, pose: Pose2, obstacle: &ConvexPolygon2) -> Separation {
    let identity = Pose::new(Vector::new(0.0, 0.0), 0.0);
    let contact = query::contact(&pose.parry(), footprint.shape(), &identity, obstacle.shape(), f64::MAX);
    match contact {
        Ok(Some(c)) if c.dist.is_finite() && c.normal1.x.is_finite() && c.normal1.y.is_finite() => {
            // normal1 is the robot's outward normal at its witness point (towards the obstacle).
            Separation { distance: c.dist, normal: -Vec2::new(c.normal1.x, c.normal1.y) }
        }
        _ => {
            let sat = separating_axis(footprint, pose, obstacle);
            Separation { distance: sat.distance.min(0.0), normal: sat.normal }
        }
    }
}

/// The separating-axis answer for the footprint at `pose` and `obstacle`: over the edge normals
/// of both polygons, the largest gap between their projections, with its axis oriented from
/// the obstacle towards the robot. For overlapping convex polygons it is exactly minus the
/// penetration depth; for separated ones a lower bound of the distance (the projection onto an
/// axis never lengthens a segment). Plain arithmetic on the vertices, no iteration: it always
/// answers.
pub fn separating_axis(footprint: &ConvexPolygon2, pose: Pose2, obstacle: &ConvexPolygon2) -> Separation {
    let robot: Vec<Vec2> = footprint.vertices().iter().map(|z| pose.apply(*z)).collect();
    let project = |pts: &[Vec2], axis: Vec2| {
        pts.iter().map(|p| axis.dot(p)).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| (lo.min(s), hi.max(s)))
    };
    let (sin, cos) = pose.theta.sin_cos();
    let body_normals = footprint.normals().iter().map(|n| Vec2::new(cos * n.x - sin * n.y, sin * n.x + cos * n.y));
    let mut best = Separation { distance: f64::NEG_INFINITY, normal: Vec2::new(1.0, 0.0) };
    for axis in obstacle.normals().iter().copied().chain(body_normals) {
        let (r_lo, r_hi) = project(&robot, axis);
        let (o_lo, o_hi) = project(obstacle.vertices(), axis);
        // The gap on either side of the obstacle along this axis; the robot lies on the side
        // with the larger one.
        let (gap, normal) = if r_lo - o_hi >= o_lo - r_hi { (r_lo - o_hi, axis) } else { (o_lo - r_hi, -axis) };
        if gap > best.distance {
            best = Separation { distance: gap, normal };
        }
    }
    if !best.distance.is_finite() {
        // Only reachable with non-finite poses, which admission refuses: the shapes are taken as
        // touching.
        best.distance = 0.0;
    }
    best
}

/// Exact unsigned distance (0 when touching or overlapping) between the footprint at `pose` and
/// `obstacle`, from parry's distance query; should parry not answer with a finite number, the
/// separating-axis lower bound (never more than the true distance).
pub fn distance(footprint: &ConvexPolygon2, pose: Pose2, obstacle: &ConvexPolygon2) -> f64 {
    let identity = Pose::new(Vector::new(0.0, 0.0), 0.0);
    match query::distance(&pose.parry(), footprint.shape(), &identity, obstacle.shape()) {
        Ok(d) if d.distance.is_finite() => d.distance,
        _ => separating_axis(footprint, pose, obstacle).distance.max(0.0),
    }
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

    /// An obstacle edge flush with the footprint's front edge, at 2000 headings: parry's contact
    /// query gives up on about one in nine (it returned `None`, which was `expect`ed); the
    /// separation still answers, with a touching distance and the edge's normal.
    #[test]
    fn touching_shapes_have_a_separation() {
        let fp = ConvexPolygon2::rectangle(Vec2::zeros(), v(0.6, 0.4), 0.0).unwrap();
        let identity = Pose::new(Vector::new(0.0, 0.0), 0.0);
        let mut parry_gave_up = 0;
        for k in 0..2000 {
            let pose = Pose2::new(6.62274, 8.27040, k as f64 * 0.00314);
            let corners = [(0.3, -0.2), (1.3, -0.2), (1.3, 0.2), (0.3, 0.2)].map(|(x, y)| pose.apply(v(x, y)));
            let o = ConvexPolygon2::new(&corners).unwrap();
            let raw = query::contact(&pose.parry(), fp.shape(), &identity, o.shape(), f64::MAX);
            if !matches!(raw, Ok(Some(_))) {
                parry_gave_up += 1;
            }
            let sep = separation(&fp, pose, &o);
            assert!(sep.distance.abs() < 1e-9, "heading {}: {sep:?}", pose.theta);
            let ahead = v(pose.theta.cos(), pose.theta.sin());
            assert!((sep.normal + ahead).norm() < 1e-6, "the normal points from the box to the robot: {sep:?}");
            assert!(distance(&fp, pose, &o) < 1e-9);
        }
        assert!(parry_gave_up > 0, "the configuration still makes parry give up");
    }

    /// The separating-axis answer is parry's penetration depth on overlapping pairs and a lower
    /// bound of the distance on separated ones.
    #[test]
    fn separating_axis_matches_parry() {
        let fp = ConvexPolygon2::new(&[v(-0.3, -0.2), v(0.3, -0.2), v(0.4, 0.0), v(0.3, 0.2), v(-0.3, 0.2)]).unwrap();
        let o = ConvexPolygon2::new(&[v(0.0, 0.0), v(1.0, -0.2), v(1.3, 0.6), v(0.2, 0.9)]).unwrap();
        let mut seed = 1u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..500 {
            let pose = Pose2::new(-1.0 + 3.0 * next(), -1.0 + 2.5 * next(), 6.3 * next());
            let sat = separating_axis(&fp, pose, &o);
            let exact = separation(&fp, pose, &o);
            if exact.distance < -1e-6 {
                assert!((sat.distance - exact.distance).abs() < 1e-9, "{sat:?} vs {exact:?}");
            } else {
                assert!(sat.distance <= distance(&fp, pose, &o) + 1e-9, "{sat:?} vs {exact:?}");
            }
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
