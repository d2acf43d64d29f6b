//! Queries between shapes: the exact separation and distance of the footprint at a pose and an
//! obstacle (parry, with a separating-axis fallback), segment crossing and point membership.

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query;

use super::{ConvexPolygon2, Pose2, Vec2};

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

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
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
}
