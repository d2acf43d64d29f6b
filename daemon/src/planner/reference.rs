//! The global reference path and the local window of it that one replan tracks.

use crate::model::geometry::Vec2;

/// A polyline with its cumulative arc length.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    points: Vec<Vec2>,
    arc: Vec<f64>,
}

impl Polyline {
    /// A polyline through `points` (repeated consecutive points are dropped).
    pub fn new(points: &[Vec2]) -> Self {
        let mut pts: Vec<Vec2> = Vec::with_capacity(points.len());
        for p in points {
            if pts.last().is_none_or(|q: &Vec2| (p - q).norm() > 1e-9) {
                pts.push(*p);
            }
        }
        let mut arc = vec![0.0];
        for w in pts.windows(2) {
            let before = arc.last().copied().unwrap_or(0.0);
            arc.push(before + (w[1] - w[0]).norm());
        }
        Self { points: pts, arc }
    }

    /// Total length.
    pub fn length(&self) -> f64 {
        self.arc.last().copied().unwrap_or(0.0)
    }

    /// Distance from `p` to the nearest point of the polyline, metres.
    pub fn distance(&self, p: Vec2) -> f64 {
        if let [only] = self.points.as_slice() {
            return (p - only).norm();
        }
        self.points
            .windows(2)
            .map(|w| {
                let d = w[1] - w[0];
                let t = ((p - w[0]).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
                (p - (w[0] + d * t)).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The point at arc length `s` (clamped to the ends) and the heading of its segment.
    pub fn at(&self, s: f64) -> (Vec2, f64) {
        if self.points.len() <= 1 {
            // A single point (or none: a polyline through nothing is the origin).
            return (self.points.first().copied().unwrap_or_else(Vec2::zeros), 0.0);
        }
        let s = s.clamp(0.0, self.length());
        let i = match self.arc.partition_point(|&a| a <= s) {
            0 => 0,
            k => (k - 1).min(self.points.len() - 2),
        };
        let d = self.points[i + 1] - self.points[i];
        let seg = self.arc[i + 1] - self.arc[i];
        let t = ((s - self.arc[i]) / seg).clamp(0.0, 1.0);
        (self.points[i] + d * t, d.y.atan2(d.x))
    }

    /// Arc length of the point of the polyline closest to `p`, among points with arc length at
    /// least `s_min` (so that a path that doubles back is not projected onto its past).
    pub fn project(&self, p: Vec2, s_min: f64) -> f64 {
        if self.points.len() <= 1 {
            return 0.0;
        }
        let mut best = (f64::MAX, s_min.clamp(0.0, self.length()));
        for i in 0..self.points.len() - 1 {
            if self.arc[i + 1] < s_min {
                continue;
            }
            let (a, b) = (self.points[i], self.points[i + 1]);
            let d = b - a;
            let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            let mut s = self.arc[i] + t * (self.arc[i + 1] - self.arc[i]);
            let mut q = a + d * t;
            if s < s_min {
                s = s_min;
                q = self.at(s).0;
            }
            let dist = (p - q).norm();
            if dist < best.0 {
                best = (dist, s);
            }
        }
        best.1
    }
}

/// Speed allowed `remaining` metres before the end of a path when braking at `decel`:
/// `min(v_nom, sqrt(2 decel remaining))`.
pub(crate) fn approach_speed(v_nom: f64, decel: f64, remaining: f64) -> f64 {
    v_nom.min((2.0 * decel * remaining.max(0.0)).sqrt())
}

/// The reference one replan tracks: H poses sampled at the nominal speed ahead of the robot's
/// projection, and H reference speeds that taper to zero at the goal.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ReferenceWindow {
    /// `(x, y, theta)` for steps 1..=H (world frame).
    pub poses: Vec<[f64; 3]>,
    /// Reference speed for controls 0..H.
    pub speeds: Vec<f64>,
    /// Arc length of the robot's projection onto the reference.
    pub progress: f64,
}

impl ReferenceWindow {
    /// Samples the window: `s_h = s_0 + h v_nom T0`.
    pub fn sample(path: &Polyline, robot: Vec2, s_min: f64, horizon: usize, dt: f64, v_nom: f64, decel: f64) -> Self {
        let s0 = path.project(robot, s_min);
        let poses = (1..=horizon)
            .map(|h| {
                let (p, th) = path.at(s0 + h as f64 * v_nom * dt);
                [p.x, p.y, th]
            })
            .collect();
        let speeds =
            (0..horizon).map(|h| approach_speed(v_nom, decel, path.length() - (s0 + h as f64 * v_nom * dt))).collect();
        Self { poses, speeds, progress: s0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyline_sampling_and_projection() {
        let p = Polyline::new(&[Vec2::new(0., 0.), Vec2::new(4., 0.), Vec2::new(4., 3.)]);
        assert_eq!(p.length(), 7.0);
        let (q, th) = p.at(5.0);
        assert!((q - Vec2::new(4., 1.)).norm() < 1e-12 && (th - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((p.project(Vec2::new(2., 1.), 0.0) - 2.0).abs() < 1e-12);
        assert!((p.project(Vec2::new(2., 1.), 4.5) - 5.0).abs() < 1e-12);
        assert!((p.project(Vec2::new(2., -1.), 4.5) - 4.5).abs() < 1e-12, "never behind s_min");
        assert!((p.distance(Vec2::new(2., 1.)) - 1.0).abs() < 1e-12);
        assert!((p.distance(Vec2::new(5., 2.)) - 1.0).abs() < 1e-12, "nearest on the second segment");
        assert!((p.distance(Vec2::new(4., 5.)) - 2.0).abs() < 1e-12, "beyond the end: the end point");
        let w = ReferenceWindow::sample(&p, Vec2::new(0., 0.5), 0.0, 50, 0.2, 1.0, 0.5);
        assert_eq!(w.poses.len(), 50);
        assert_eq!(w.poses[49][..2], [4.0, 3.0]);
        assert!(w.speeds[0] == 1.0 && w.speeds[49] < 0.5);
    }
}
