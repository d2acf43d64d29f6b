//! The known static map: returns on it are not obstacles to track.
//!
//! A return within `tolerance` of a map polygon (the scenario's static obstacles) is taken as
//! the map seen again and dropped before segmentation, so only what the map does not hold is
//! clustered and tracked, and the planner gets the map's exact shapes instead of their scanned
//! outlines. `tolerance` covers the range noise and the localisation error (3 sigma plus the
//! pose error the robot stack admits); a mover brushing past a wall closer than that loses the
//! returns it has within it, and is seen by the rest.

use parry2d_f64::math::Vector;
use parry2d_f64::query::PointQuery;
use parry2d_f64::shape::ConvexPolygon;
use thiserror::Error;

/// A map polygon that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("map polygon {index} is not a usable convex polygon")]
pub struct MapError {
    /// Its index in the map.
    pub index: usize,
    /// What the wire's polygon check says of it.
    #[source]
    pub issue: cldnav_schema::validate::PolygonIssue,
}

/// The known static obstacles.
#[derive(Debug, Clone, Default)]
pub struct StaticMap {
    shapes: Vec<ConvexPolygon>,
}

impl StaticMap {
    /// A map of convex polygons (either orientation), checked as the daemon checks obstacles.
    pub fn new(polygons: &[Vec<[f64; 2]>]) -> Result<Self, MapError> {
        let mut shapes = Vec::with_capacity(polygons.len());
        for (index, p) in polygons.iter().enumerate() {
            cldnav_schema::validate::check_convex(p).map_err(|issue| MapError { index, issue })?;
            let points: Vec<Vector> = p.iter().map(|v| Vector::new(v[0], v[1])).collect();
            let shape = ConvexPolygon::from_convex_hull(&points)
                .ok_or(MapError { index, issue: cldnav_schema::validate::PolygonIssue::Degenerate(0) })?;
            shapes.push(shape);
        }
        Ok(Self { shapes })
    }

    /// Whether `p` lies within `tolerance` of a map polygon (or inside one).
    pub fn holds(&self, p: Vector, tolerance: f64) -> bool {
        self.shapes.iter().any(|s| s.distance_to_local_point(p, true) <= tolerance)
    }
}
