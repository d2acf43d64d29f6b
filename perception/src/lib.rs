//! Convex obstacles with their estimated motion from a 2D laser scan, for the cldnav planner.
//!
//! One call per scan ([`Perception::process`]): the scan's returns in the world frame
//! ([`Scan::returns`], refused with a typed [`ScanError`] when its layout cannot be read),
//! those on the known map dropped ([`StaticMap`]), the rest clustered by the adaptive
//! breakpoint detector (`segment`), each cluster cut into convex pieces inflated by the range
//! noise (`pieces`), the clusters followed over time by a constant-velocity Kalman filter
//! (`tracker`). Out come polygons and motions ready for the client's
//! `publish_obstacles(polygons, motions)`: never more than the wire's 64 obstacles (the
//! farthest dropped first, and counted) of at most 16 vertices each, every polygon passing the
//! wire's convexity check. A piece of a moving track carries the track's velocity and a growth
//! from its uncertainty; everything else stands still.
//!
//! ```
//! use cldnav_perception::{Perception, PerceptionSettings, Scan, SensorPose};
//!
//! let mut perception = Perception::new(PerceptionSettings::default()).unwrap();
//! // A box 3 m ahead, seen over 21 beams of a 0.01 rad scan.
//! let ranges: Vec<f64> = (0..101).map(|i| if (40..=60).contains(&i) { 3.0 } else { f64::INFINITY }).collect();
//! let scan = Scan { ranges: &ranges, angle_min: -0.5, angle_increment: 0.01, range_min: 0.1, range_max: 30.0, stamp_s: 0.0 };
//! let out = perception.process(&scan, SensorPose::default()).unwrap();
//! assert_eq!(out.polygons.len(), 1);
//! assert_eq!(out.motions[0], cldnav_schema::motion::MotionWire::STATIC); // not yet confirmed moving
//! ```

mod outline;
mod outline_grid;
mod pieces;
mod scan;
mod segment;
mod static_map;
mod tracker;

/// The convex hull of points (duplicates and fewer than three distinct points handled), as the
/// pieces are made: for other convex outlines a robot stack builds (the ROS bridge's).
pub use pieces::hull_of as convex_hull;
pub use scan::{Returns, Scan, ScanError, SensorPose, MAX_BEAMS};
pub use static_map::{MapError, StaticMap};
pub use tracker::{Sighting, Track, Tracker, TrackerSettings};

use cldnav_schema::capacity::MAX_OBSTACLES;
use cldnav_schema::motion::{MotionWire, MAX_OBSTACLE_GROWTH};
use parry2d_f64::math::Vector;
use thiserror::Error;

/// Settings of the perception front, with defaults for a 2D lidar of 1-2 cm range noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerceptionSettings {
    /// Range noise (one sigma), metres (default 0.01). Pieces are inflated by three of it.
    pub range_sigma: f64,
    /// Shallowest incidence angle on one surface, radians (default 10 degrees): the breakpoint
    /// detector's `lambda`.
    pub incidence_min_rad: f64,
    /// A cluster no wider than this is one piece, its hull, metres (default 1.0).
    pub blob_m: f64,
    /// Split-and-merge tolerance, metres (default 0.05).
    pub split_m: f64,
    /// Fewest returns of a cluster that counts (default 3; fewer is taken as noise).
    pub min_returns: usize,
    /// A cluster wider than this is not tracked (a wall's visible part moves with the robot):
    /// it stands still, metres (default 3.0).
    pub max_tracked_m: f64,
    /// How close to the map a return is the map seen again, metres (default 0.1: 3 sigma plus
    /// 7 cm of localisation error).
    pub map_tolerance_m: f64,
    /// The tracker's settings.
    pub tracker: TrackerSettings,
}

impl Default for PerceptionSettings {
    fn default() -> Self {
        Self {
            range_sigma: 0.01,
            incidence_min_rad: 10f64.to_radians(),
            blob_m: 1.0,
            split_m: 0.05,
            min_returns: 3,
            max_tracked_m: 3.0,
            map_tolerance_m: 0.1,
            tracker: TrackerSettings::default(),
        }
    }
}

/// A setting out of its range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("perception setting `{field}` = {value} must lie in {range}")]
pub struct SettingsError {
    /// The setting.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// Its range, as text.
    pub range: &'static str,
}

impl PerceptionSettings {
    /// Refuses a setting out of its range (each finite; distances positive and at most 100 m;
    /// the incidence angle in (0, pi/2); at least one return and one hit).
    pub fn validate(&self) -> Result<(), SettingsError> {
        let t = &self.tracker;
        let positive = "(0, 100]";
        for (field, value) in [
            ("range_sigma", self.range_sigma),
            ("blob_m", self.blob_m),
            ("split_m", self.split_m),
            ("max_tracked_m", self.max_tracked_m),
            ("map_tolerance_m", self.map_tolerance_m),
            ("tracker.accel_noise", t.accel_noise),
            ("tracker.centroid_sigma", t.centroid_sigma),
            ("tracker.initial_speed_sigma", t.initial_speed_sigma),
            ("tracker.max_unseen_s", t.max_unseen_s),
            ("tracker.moving_speed", t.moving_speed),
        ] {
            if !(value > 0.0 && value <= 100.0) {
                return Err(SettingsError { field, value, range: positive });
            }
        }
        let lambda = self.incidence_min_rad;
        if !(lambda > 0.0 && lambda < std::f64::consts::FRAC_PI_2) {
            return Err(SettingsError { field: "incidence_min_rad", value: lambda, range: "(0, pi/2)" });
        }
        if self.min_returns == 0 || t.confirm_hits == 0 {
            let field = if self.min_returns == 0 { "min_returns" } else { "tracker.confirm_hits" };
            return Err(SettingsError { field, value: 0.0, range: "[1, ...)" });
        }
        Ok(())
    }
}

/// What one scan gave.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Obstacles {
    /// Convex polygons, world frame, counter-clockwise, at most 16 vertices each.
    pub polygons: Vec<Vec<[f64; 2]>>,
    /// The motion of each polygon, at the scan's stamp.
    pub motions: Vec<MotionWire>,
    /// Beams without a return.
    pub no_return: usize,
    /// Returns dropped as the known map.
    pub on_map: usize,
    /// Returns in clusters too small to count.
    pub noise: usize,
    /// Pieces beyond the wire's 64 obstacles, dropped farthest first.
    pub dropped: usize,
    /// Pieces the wire's polygon check refused (none has been seen; counted, not published).
    pub refused: usize,
}

/// A cluster's pieces, and its sighting when it is tracked.
type Shaped = (Vec<Vec<Vector>>, Option<Sighting>);

/// The perception front: settings, the known map and the tracker's state between scans.
#[derive(Debug, Clone)]
pub struct Perception {
    settings: PerceptionSettings,
    map: StaticMap,
    tracker: Tracker,
}

impl Perception {
    /// A front with `settings` (checked) and no map.
    pub fn new(settings: PerceptionSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self { settings, map: StaticMap::default(), tracker: Tracker::default() })
    }

    /// The same front with a known static map.
    pub fn with_map(self, map: StaticMap) -> Self {
        Self { map, ..self }
    }

    /// The live tracks.
    pub fn tracks(&self) -> &[Track] {
        self.tracker.tracks()
    }

    /// One scan, taken by the sensor at `pose`, into obstacles (see the crate documentation).
    pub fn process(&mut self, scan: &Scan<'_>, pose: SensorPose) -> Result<Obstacles, ScanError> {
        let s = self.settings;
        let mut returns = scan.returns(pose)?;
        let mut out = Obstacles { no_return: returns.no_return, ..Obstacles::default() };
        out.on_map = self.drop_map(&mut returns);
        let groups =
            segment::clusters(&returns, scan.angle_increment, s.incidence_min_rad, s.range_sigma, scan.full_turn());
        let clusters = joined(&returns, &groups);
        let (kept, noise): (Vec<_>, Vec<_>) = clusters.into_iter().partition(|c| c.len() >= s.min_returns);
        out.noise = noise.iter().map(Vec::len).sum();
        let shaped: Vec<Shaped> = kept
            .iter()
            .map(|c| {
                let pieces = pieces::pieces(c, s.blob_m, s.split_m, 3.0 * s.range_sigma);
                let width = pieces::width(c);
                (pieces, (width <= s.max_tracked_m).then(|| Sighting { centroid: vertex_centroid(c), width }))
            })
            .collect();
        let sighted: Vec<Sighting> = shaped.iter().filter_map(|(_, c)| *c).collect();
        let assigned = self.tracker.update(scan.stamp_s, &sighted, &s.tracker);
        let tracked: Vec<&Vec<Vector>> =
            kept.iter().zip(&shaped).filter(|(_, (_, c))| c.is_some()).map(|(c, _)| c).collect();
        let tolerance = 3.0 * std::f64::consts::SQRT_2 * s.range_sigma + 0.01;
        for (k, points) in assigned.iter().zip(tracked) {
            if let Some(t) = self.tracker.track_mut(*k) {
                t.observe_outline(points.clone(), scan.stamp_s, tolerance, &s.tracker);
            }
        }
        let mut next = assigned.iter();
        let mut all: Vec<(f64, Vec<[f64; 2]>, MotionWire)> = Vec::new();
        for (pieces, centroid) in shaped {
            let track = centroid.and_then(|_| next.next()).and_then(|k| self.tracker.tracks().get(*k));
            let motion = track.filter(|t| t.confirmed(&s.tracker) && t.moving()).map_or(MotionWire::STATIC, |t| {
                let v = t.velocity();
                MotionWire {
                    vx: v[0],
                    vy: v[1],
                    yaw_rate: 0.0,
                    growth: (2.0 * t.speed_sigma()).min(MAX_OBSTACLE_GROWTH),
                }
            });
            for p in pieces {
                let vertices: Vec<[f64; 2]> = p.iter().map(|v| [v.x, v.y]).collect();
                // Convex by construction; a piece the wire's check still refuses (rounding on a
                // tiny polygon) is dropped and counted rather than published.
                if cldnav_schema::validate::check_convex(&vertices).is_err() {
                    out.refused += 1;
                    continue;
                }
                let far = p.iter().map(|v| (*v - Vector::new(pose.x, pose.y)).length()).fold(f64::INFINITY, f64::min);
                all.push((far, vertices, motion));
            }
        }
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        out.dropped = all.len().saturating_sub(MAX_OBSTACLES);
        all.truncate(MAX_OBSTACLES);
        (out.polygons, out.motions) = all.into_iter().map(|(_, p, m)| (p, m)).unzip();
        Ok(out)
    }

    /// Drops the returns on the known map; returns how many.
    fn drop_map(&self, returns: &mut Returns) -> usize {
        let tol = self.settings.map_tolerance_m;
        let before = returns.points.len();
        let mut kept = Returns { no_return: returns.no_return, ..Returns::default() };
        for k in (0..before).filter(|&k| !self.map.holds(returns.points[k], tol)) {
            kept.points.push(returns.points[k]);
            kept.beams.push(returns.beams[k]);
            kept.ranges.push(returns.ranges[k]);
        }
        *returns = kept;
        before - returns.points.len()
    }
}

/// The clusters' points, a cluster joined across a full turn's end put together (last part
/// first, so its points stay in angular order).
fn joined(returns: &Returns, groups: &[(usize, std::ops::Range<usize>)]) -> Vec<Vec<Vector>> {
    let mut out: Vec<Vec<Vector>> = Vec::with_capacity(groups.len());
    for (id, range) in groups {
        let points = returns.points[range.clone()].to_vec();
        match out.get_mut(*id) {
            Some(first) => {
                let rest = std::mem::take(first);
                *first = points.into_iter().chain(rest).collect();
            }
            None => out.push(points),
        }
    }
    out
}

/// The centroid of the vertices of the points' hull (the point the wire's velocity is for).
fn vertex_centroid(points: &[Vector]) -> [f64; 2] {
    let hull = pieces::hull_of(points);
    let n = hull.len().max(1) as f64;
    let c = hull.iter().fold(Vector::ZERO, |a, v| a + *v) / n;
    [c.x, c.y]
}
