//! Validation of every incoming sample: finite numbers, counts within capacity, convex
//! non-degenerate polygons. Each failure is a typed error that says what and where.

use crate::capacity::{MAX_COORDINATE, MAX_OBSTACLES, MAX_VERTICES};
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
pub fn check_convex(vertices: &[[f64; 2]]) -> Result<(), PolygonIssue> {
    let n = vertices.len();
    let scale = vertices.iter().map(|v| v[0].hypot(v[1])).fold(1.0_f64, f64::max);
    let area2: f64 = (0..n).map(|i| cross(vertices[i], vertices[(i + 1) % n])).sum();
    if area2.abs() <= 1e-12 * scale * scale {
        return Err(PolygonIssue::Degenerate(0));
    }
    let sign = area2.signum();
    let mut winding = 0.0;
    for i in 0..n {
        let (a, b, c) = (vertices[i], vertices[(i + 1) % n], vertices[(i + 2) % n]);
        let d1 = [b[0] - a[0], b[1] - a[1]];
        let d2 = [c[0] - b[0], c[1] - b[1]];
        if d1[0].hypot(d1[1]) <= 1e-9 * scale {
            return Err(PolygonIssue::Degenerate((i + 1) % n));
        }
        let turn = cross(d1, d2) * sign;
        if turn.abs() <= 1e-9 * scale * scale {
            return Err(PolygonIssue::Degenerate((i + 1) % n));
        }
        if turn < 0.0 {
            return Err(PolygonIssue::NotConvex((i + 1) % n));
        }
        winding += (cross(d1, d2) * sign).atan2(d1[0] * d2[0] + d1[1] * d2[1]);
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
    }
    Ok(())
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
