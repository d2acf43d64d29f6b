//! Validation of every incoming sample: finite numbers, counts within capacity, convex
//! non-degenerate polygons, obstacle motions within range. Each failure is a typed error that says what and where.

use crate::capacity::{MAX_COORDINATE, MAX_OBSTACLES, MAX_VERTICES};
use crate::motion::{check_motion, MotionIssue};
use crate::{ObstacleSample, StateSample};

/// Why an incoming sample was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    /// A number is NaN or infinite.
    #[error("{field} is not a finite number")]
    NotFinite {
        /// Which field.
        field: String,
    },
    /// A coordinate beyond [`MAX_COORDINATE`].
    #[error("{field} is beyond {MAX_COORDINATE} m")]
    OutOfRange {
        /// Which field.
        field: String,
    },
    /// More obstacles than [`MAX_OBSTACLES`].
    #[error("{0} obstacles exceed the capacity of {MAX_OBSTACLES}")]
    TooManyObstacles(usize),
    /// A polygon with more vertices than [`MAX_VERTICES`].
    #[error("obstacle {obstacle} has {count} vertices, over the capacity of {MAX_VERTICES}")]
    TooManyVertices {
        /// Which obstacle.
        obstacle: usize,
        /// Its vertex count.
        count: usize,
    },
    /// A polygon with fewer than three vertices.
    #[error("obstacle {obstacle} has {count} vertices; a polygon needs at least 3")]
    TooFewVertices {
        /// Which obstacle.
        obstacle: usize,
        /// Its vertex count.
        count: usize,
    },
    /// A polygon that is not convex, or degenerate.
    #[error("obstacle {obstacle}: {issue}")]
    BadPolygon {
        /// Which obstacle.
        obstacle: usize,
        /// What is wrong.
        issue: PolygonIssue,
    },
    /// A motion out of range (a non-finite field is [`InputError::NotFinite`]).
    #[error("{field}: {issue}")]
    BadMotion {
        /// Which field (`obstacles[2].motion.yaw_rate`).
        field: String,
        /// What is wrong.
        issue: MotionIssue,
    },
    /// A motion list whose length is neither zero nor the number of polygons.
    #[error("{motions} motions given for {polygons} polygons (give none, or one per polygon)")]
    MotionCount {
        /// Motions given.
        motions: usize,
        /// Polygons given.
        polygons: usize,
    },
}

/// What is wrong with a polygon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PolygonIssue {
    /// Zero area, repeated or collinear vertices.
    #[error("polygon is degenerate (zero area, repeated or collinear vertices near vertex {0})")]
    Degenerate(usize),
    /// The boundary turns both ways or winds more than once.
    #[error("polygon is not convex (near vertex {0})")]
    NotConvex(usize),
}

/// Checks that finite `vertices` (at least 3, either orientation) form a convex polygon with
/// non-zero area, no repeated and no collinear consecutive vertices, winding exactly once.
///
/// With `t_i = (v_{i+1} - v_i) x (v_{i+2} - v_{i+1})` the turn at vertex `i + 1`: all `t_i`
/// share one sign and are clear of zero, and the exterior angles sum to `2 pi`.
///
/// The tolerances belong to the polygon, not to its place: lengths are compared with its
/// bounding-box diagonal `L` (areas with `L^2`), and the area is summed relative to the first
/// vertex. A floor keeps what the coordinates cannot resolve degenerate: an edge must be
/// longer than 1 nm and than 1000 ulps of the largest coordinate (0.1 um at 5e5 m), a turn
/// clear of the rounding of its own cross product. (The tolerances once scaled with the
/// distance from the origin, so a 20 m box at 5e5 m was refused as degenerate: issue 13.)
pub fn check_convex(vertices: &[[f64; 2]]) -> Result<(), PolygonIssue> {
    let n = vertices.len();
    let Some(&origin) = vertices.first() else { return Err(PolygonIssue::Degenerate(0)) };
    let (mut lo, mut hi, mut magnitude) = (origin, origin, 0.0_f64);
    for v in vertices {
        lo = [lo[0].min(v[0]), lo[1].min(v[1])];
        hi = [hi[0].max(v[0]), hi[1].max(v[1])];
        magnitude = magnitude.max(v[0].abs()).max(v[1].abs());
    }
    let size = (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
    // Absolute rounding of a coordinate difference at this distance from the origin.
    let noise = 4.0 * f64::EPSILON * magnitude;
    let min_edge = (1e-9 * size).max(1e-9).max(250.0 * noise);
    let local = |i: usize| {
        let v = vertices[i % n];
        [v[0] - origin[0], v[1] - origin[1]]
    };
    let area2: f64 = (0..n).map(|i| cross(local(i), local(i + 1))).sum();
    if area2.is_nan() || area2.abs() <= 1e-12 * size * size + 4.0 * n as f64 * noise * size {
        return Err(PolygonIssue::Degenerate(0));
    }
    let sign = area2.signum();
    let mut winding = 0.0;
    for i in 0..n {
        let (a, b, c) = (vertices[i], vertices[(i + 1) % n], vertices[(i + 2) % n]);
        let d1 = [b[0] - a[0], b[1] - a[1]];
        let d2 = [c[0] - b[0], c[1] - b[1]];
        let (l1, l2) = (d1[0].hypot(d1[1]), d2[0].hypot(d2[1]));
        if l1 <= min_edge {
            return Err(PolygonIssue::Degenerate((i + 1) % n));
        }
        let turn = cross(d1, d2) * sign;
        if turn.abs() <= 1e-9 * size * size + 4.0 * noise * (l1 + l2) {
            return Err(PolygonIssue::Degenerate((i + 1) % n));
        }
        if turn < 0.0 {
            return Err(PolygonIssue::NotConvex((i + 1) % n));
        }
        winding += turn.atan2(d1[0] * d2[0] + d1[1] * d2[1]);
    }
    if (winding - std::f64::consts::TAU).abs() > 1e-6 {
        return Err(PolygonIssue::NotConvex(0));
    }
    Ok(())
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn finite(field: &str, values: &[f64]) -> Result<(), InputError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(InputError::NotFinite { field: field.to_string() })
    }
}

/// Finite and within [`MAX_COORDINATE`] in magnitude.
pub fn coordinates(field: &str, values: &[f64]) -> Result<(), InputError> {
    finite(field, values)?;
    if values.iter().all(|v| v.abs() <= MAX_COORDINATE) {
        Ok(())
    } else {
        Err(InputError::OutOfRange { field: field.to_string() })
    }
}

/// Validates a state sample: every number finite, the pose within [`MAX_COORDINATE`].
pub fn state(s: &StateSample) -> Result<(), InputError> {
    coordinates("state.pose", &s.pose)?;
    coordinates("state.control", &s.control)
}

/// Validates an obstacle sample: count within capacity, every polygon 3 to [`MAX_VERTICES`]
/// finite vertices forming a convex, non-degenerate polygon.
pub fn obstacles(o: &ObstacleSample) -> Result<(), InputError> {
    if o.count as usize > MAX_OBSTACLES {
        return Err(InputError::TooManyObstacles(o.count as usize));
    }
    for (i, p) in o.used().iter().enumerate() {
        let count = p.vertex_count as usize;
        if count > MAX_VERTICES {
            return Err(InputError::TooManyVertices { obstacle: i, count });
        }
        if count < 3 {
            return Err(InputError::TooFewVertices { obstacle: i, count });
        }
        for (j, v) in p.used().iter().enumerate() {
            coordinates(&format!("obstacles[{i}].vertices[{j}]"), v)?;
        }
        check_convex(p.used()).map_err(|issue| InputError::BadPolygon { obstacle: i, issue })?;
        motion(i, &p.motion)?;
    }
    Ok(())
}

/// Validates the motion of obstacle `i` ([`check_motion`]); the error names the field,
/// `obstacles[i].motion.<field>`.
pub fn motion(i: usize, m: &crate::motion::MotionWire) -> Result<(), InputError> {
    check_motion(m.vx, m.vy, m.yaw_rate, m.growth).map_err(|issue| {
        let field = format!("obstacles[{i}].motion.{}", issue.field());
        match issue {
            MotionIssue::NotFinite(_) => InputError::NotFinite { field },
            _ => InputError::BadMotion { field, issue },
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use iceoryx2::prelude::PlacementDefault;

    fn empty_obstacles() -> Box<ObstacleSample> {
        let mut b = Box::<std::mem::MaybeUninit<ObstacleSample>>::new_uninit();
        // SAFETY: placement_default initialises every field of the uninitialised allocation.
        unsafe {
            ObstacleSample::placement_default(b.as_mut_ptr().cast());
            b.assume_init().assume_init()
        }
    }

    #[test]
    fn every_motion_field_is_validated_and_named() {
        use crate::motion::MotionWire;
        let square = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let mut o = empty_obstacles();
        let ok = MotionWire { vx: 1.0, vy: -2.0, yaw_rate: 0.5, growth: 0.2 };
        o.fill_moving(&[square.clone(), square.clone()], &[MotionWire::STATIC, ok]).unwrap();
        assert_eq!(o.polygons[1].motion, ok);
        assert_eq!(obstacles(&o), Ok(()));
        let cases = [
            (MotionWire { vx: f64::NAN, ..ok }, "obstacles[1].motion.vx is not a finite number"),
            (MotionWire { vy: f64::INFINITY, ..ok }, "obstacles[1].motion.vy is not a finite number"),
            (MotionWire { yaw_rate: f64::NAN, ..ok }, "obstacles[1].motion.yaw_rate is not a finite number"),
            (MotionWire { growth: f64::NAN, ..ok }, "obstacles[1].motion.growth is not a finite number"),
            (MotionWire { vx: 30.0, vy: 0.5, ..ok }, "obstacles[1].motion.velocity: speed"),
            (MotionWire { yaw_rate: -10.5, ..ok }, "obstacles[1].motion.yaw_rate: `yaw_rate` -10.5"),
            (MotionWire { growth: -0.01, ..ok }, "obstacles[1].motion.growth: `growth` -0.01"),
        ];
        for (bad, message) in cases {
            o.polygons[1].motion = bad;
            let e = obstacles(&o).unwrap_err().to_string();
            assert!(e.starts_with(message), "{e}");
        }
        // A motion list of another length is a typed refusal, and fill leaves every motion static.
        let e = o.fill_moving(std::slice::from_ref(&square), &[ok, ok]).unwrap_err();
        assert_eq!(e, InputError::MotionCount { motions: 2, polygons: 1 });
        o.fill(&[square.clone(), square]).unwrap();
        assert!(o.used().iter().all(|p| p.motion == MotionWire::STATIC));
    }

    #[test]
    fn convexity() {
        assert_eq!(check_convex(&[[0., 0.], [1., 0.], [1., 1.], [0., 1.]]), Ok(()));
        assert_eq!(check_convex(&[[0., 0.], [0., 1.], [1., 1.], [1., 0.]]), Ok(()), "clockwise is fine");
        assert!(matches!(
            check_convex(&[[0., 0.], [2., 0.], [1., 0.5], [2., 2.], [0., 2.]]),
            Err(PolygonIssue::NotConvex(_))
        ));
        assert!(matches!(check_convex(&[[0., 0.], [1., 0.], [2., 0.]]), Err(PolygonIssue::Degenerate(_))));
        let star: Vec<[f64; 2]> = (0..5)
            .map(|i| {
                let a = i as f64 * 4.0 * std::f64::consts::PI / 5.0;
                [a.cos(), a.sin()]
            })
            .collect();
        assert!(matches!(check_convex(&star), Err(PolygonIssue::NotConvex(_))));
    }

    /// A `w` x `h` rectangle centred at `c`, turned by `heading`.
    fn rectangle(c: [f64; 2], w: f64, h: f64, heading: f64) -> Vec<[f64; 2]> {
        let (s, k) = heading.sin_cos();
        [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
            .iter()
            .map(|[x, y]| [c[0] + k * x * w - s * y * h, c[1] + s * x * w + k * y * h])
            .collect()
    }

    #[test]
    fn tolerances_scale_with_the_polygon_not_with_its_distance_from_the_origin() {
        // Site coordinates around 5e5 m (issue 13, finding 6): these were refused as degenerate.
        for c in [[5e5, 5e5], [-7e5, 3e5], [9.9e5, -9.9e5]] {
            for (w, h) in [(1.0, 1.0), (20.0, 20.0), (0.3, 2.0), (0.05, 0.05)] {
                for heading in [0.0, 0.3, 2.79187] {
                    let p = rectangle(c, w, h, heading);
                    assert_eq!(check_convex(&p), Ok(()), "{w} x {h} m at {c:?}, heading {heading}");
                    let rev: Vec<_> = p.iter().rev().copied().collect();
                    assert_eq!(check_convex(&rev), Ok(()), "clockwise {w} x {h} m at {c:?}");
                }
            }
            let triangle = [[c[0], c[1]], [c[0] + 1.0, c[1]], [c[0], c[1] + 1.0]];
            assert_eq!(check_convex(&triangle), Ok(()));
        }
    }

    #[test]
    fn degenerate_polygons_are_refused_far_from_the_origin_too() {
        let c = [5e5, 5e5];
        // Collinear, repeated, and thinner than the coordinates can resolve (1 ulp there is
        // 1.2e-10 m).
        let collinear = [[c[0], c[1]], [c[0] + 1.0, c[1]], [c[0] + 2.0, c[1]]];
        assert!(matches!(check_convex(&collinear), Err(PolygonIssue::Degenerate(_))));
        let repeated = [[c[0], c[1]], [c[0] + 1.0, c[1]], [c[0] + 1.0, c[1]], [c[0], c[1] + 1.0]];
        assert!(matches!(check_convex(&repeated), Err(PolygonIssue::Degenerate(_))));
        for thin in [1e-9, 1e-8] {
            let sliver = rectangle(c, 1.0, thin, 0.0);
            assert!(matches!(check_convex(&sliver), Err(PolygonIssue::Degenerate(_))), "{thin} m thin");
        }
        let tiny = rectangle(c, 1e-8, 1e-8, 0.4);
        assert!(matches!(check_convex(&tiny), Err(PolygonIssue::Degenerate(_))));
        // A real non-convex one is still found.
        let dent =
            [[c[0], c[1]], [c[0] + 2.0, c[1]], [c[0] + 1.0, c[1] + 0.5], [c[0] + 2.0, c[1] + 2.0], [c[0], c[1] + 2.0]];
        assert!(matches!(check_convex(&dent), Err(PolygonIssue::NotConvex(_))));
        // Near the origin a nanometre edge stays degenerate, as before.
        assert!(matches!(check_convex(&rectangle([0.0, 0.0], 1e-9, 1e-9, 0.0)), Err(PolygonIssue::Degenerate(_))));
        assert!(matches!(check_convex(&[]), Err(PolygonIssue::Degenerate(0))));
    }

    #[test]
    fn samples() {
        let mut s = StateSample::default();
        assert_eq!(state(&s), Ok(()));
        s.pose[2] = f64::NAN;
        assert!(matches!(state(&s), Err(InputError::NotFinite { .. })));
        s.pose = [1e300, 0.0, 0.0];
        assert!(matches!(state(&s), Err(InputError::OutOfRange { .. })));

        let mut o = empty_obstacles();
        assert_eq!(obstacles(&o), Ok(()));
        o.fill(&[vec![[0., 0.], [1., 0.], [0., 1.]]]).unwrap();
        assert_eq!(obstacles(&o), Ok(()));
        o.polygons[0].vertices[1] = [0.5, 0.0];
        o.polygons[0].vertices[2] = [1.0, 0.0];
        assert!(matches!(obstacles(&o), Err(InputError::BadPolygon { obstacle: 0, .. })));
        o.polygons[0].vertex_count = 40;
        assert!(matches!(obstacles(&o), Err(InputError::TooManyVertices { obstacle: 0, count: 40 })));
        o.count = 65;
        assert_eq!(obstacles(&o), Err(InputError::TooManyObstacles(65)));
        assert!(o.fill(&vec![vec![[0., 0.]; 3]; 65]).is_err(), "fill refuses, never truncates");
    }
}
