//! Line-of-sight regions derived from the obstacle map, for sensors whose scenario gives none.
//!
//! Ground truth is the ray cast: a point `z` is in line of sight of a sensor at `s` when the
//! segment from `s` to `z` enters no obstacle; [`line_of_sight`] casts the ray `s + t (z - s)`,
//! `t in [0, 1]`, against every obstacle with parry (solid shapes, so a point inside an obstacle
//! is NLoS too).
//!
//! Region polygons (the method, exact for convex obstacles): seen from `s` outside a convex
//! obstacle `O = {z : n_i . z <= h_i}`, call an edge *visible* when `n_i . s > h_i`, and call the
//! two vertices where a visible edge meets a hidden one the *silhouette* vertices `A`, `B`. A
//! point `z` is blocked by `O` exactly when it lies in the cone from `s` spanned by `A` and `B`
//! and behind every visible edge (`n_i . z <= h_i`): the ray towards `z` first meets `O` on a
//! visible edge at `q`, and `z` is past `q` precisely when it is behind that edge, which, for a
//! point of the cone, implies being behind all visible edges. That set is the intersection of
//! half-planes, hence a convex polygon, and [`shadow`] builds it by clipping the floor's bounding
//! rectangle with those half-planes (two through `s` and the silhouette vertices, one per
//! visible edge). Shadows of different obstacles may overlap; all are NLoS, so the order of the
//! regions does not matter. Outside the floor rectangle no region applies (line of sight).

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::{Ray, RayCast};

use crate::model::channel::{PathLoss, Region};
use crate::model::geometry::{clip_half_plane, point_in_simple_polygon, ConvexPolygon2, Crossing, PolygonError, Vec2};
use crate::scenario::Scenario;

/// Margin added on every side of the scenario's bounding box to make the floor, metres.
pub const FLOOR_MARGIN_M: f64 = 1.0;

/// The floor: an axis-aligned rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floor {
    /// Lower-left corner.
    pub min: Vec2,
    /// Upper-right corner.
    pub max: Vec2,
}

impl Floor {
    /// The bounding box of the obstacles' vertices, the sensors and the reference path, grown
    /// by [`FLOOR_MARGIN_M`] on every side.
    pub fn of_scenario(sc: &Scenario) -> Self {
        let points = sc
            .obstacles
            .iter()
            .flat_map(|o| o.vertices().iter().copied())
            .chain(sc.mission.sensors.iter().map(|s| s.position))
            .chain(sc.mission.reference.iter().copied());
        let (mut min, mut max) = (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY));
        for p in points {
            min = min.inf(&p);
            max = max.sup(&p);
        }
        let m = Vec2::repeat(FLOOR_MARGIN_M);
        Self { min: min - m, max: max + m }
    }

    /// The four corners, counter-clockwise from the lower left.
    pub fn corners(&self) -> [Vec2; 4] {
        [self.min, Vec2::new(self.max.x, self.min.y), self.max, Vec2::new(self.min.x, self.max.y)]
    }

    /// Width and height.
    pub fn size(&self) -> Vec2 {
        self.max - self.min
    }

    /// Whether `z` is in the closed rectangle.
    pub fn contains(&self, z: Vec2) -> bool {
        z.x >= self.min.x && z.x <= self.max.x && z.y >= self.min.y && z.y <= self.max.y
    }
}

/// Whether the segment from `sensor` to `z` enters none of `obstacles`, by parry ray casts
/// (`Ray::new(s, z - s)` with time of impact limited to 1, solid shapes).
pub fn line_of_sight(sensor: Vec2, z: Vec2, obstacles: &[ConvexPolygon2]) -> bool {
    let ray = Ray::new(Vector::new(sensor.x, sensor.y), Vector::new(z.x - sensor.x, z.y - sensor.y));
    let identity = Pose::new(Vector::new(0.0, 0.0), 0.0);
    obstacles.iter().all(|o| o.shape().cast_ray(&identity, &ray, 1.0, true).is_none())
}

/// Drops consecutive vertices closer than `tol` (and a last one equal to the first).
fn dedup(poly: Vec<Vec2>, tol: f64) -> Vec<Vec2> {
    let mut out: Vec<Vec2> = Vec::with_capacity(poly.len());
    for p in poly {
        if out.last().is_none_or(|q| (p - q).norm() > tol) {
            out.push(p);
        }
    }
    while out.len() > 1 && (out[0] - out[out.len() - 1]).norm() <= tol {
        out.pop();
    }
    out
}

/// Twice the signed area of a polygon (positive when counter-clockwise).
fn area2(poly: &[Vec2]) -> f64 {
    (0..poly.len()).map(|i| poly[i].perp(&poly[(i + 1) % poly.len()])).sum()
}

/// The shadow of `obstacle` seen from `sensor`, cut at `floor` (see the module's method): the
/// obstacle itself plus every floor point behind it. `None` when it has no area on the floor.
/// `sensor` must be outside the obstacle (the scenario's validation ensures it).
pub fn shadow(sensor: Vec2, obstacle: &ConvexPolygon2, floor: &Floor) -> Option<Vec<Vec2>> {
    let (v, normals, offsets) = (obstacle.vertices(), obstacle.normals(), obstacle.offsets());
    let n = v.len();
    let visible: Vec<bool> = (0..n).map(|i| normals[i].dot(&sensor) > offsets[i]).collect();
    let centroid = obstacle.centroid();
    let mut poly: Vec<Vec2> = floor.corners().to_vec();
    for i in 0..n {
        if visible[i] {
            poly = clip_half_plane(&poly, normals[i], offsets[i], Crossing::Strict);
        }
        // Vertex i joins edge i-1 and edge i: a silhouette vertex where visibility changes.
        if visible[(i + n - 1) % n] != visible[i] {
            let d = v[i] - sensor;
            let mut m = Vec2::new(-d.y, d.x) / d.norm();
            if m.dot(&(centroid - sensor)) > 0.0 {
                m = -m;
            }
            // Keep the side of the line through the sensor and v[i] that holds the obstacle.
            poly = clip_half_plane(&poly, m, m.dot(&sensor), Crossing::Strict);
        }
    }
    let scale = floor.size().norm();
    let poly = drop_straight_vertices(dedup(poly, 1e-9 * scale));
    (poly.len() >= 3 && area2(&poly).abs() > 1e-9 * scale * scale).then_some(poly)
}

/// Removes vertices where the boundary (almost) does not turn, by the criterion
/// [`ConvexPolygon2::new`] refuses (`|turn| <= 1e-9 s^2`, `s` the largest vertex norm, at least 1):
/// clipping can leave a vertex a hair away from a corner or on an edge.
fn drop_straight_vertices(mut poly: Vec<Vec2>) -> Vec<Vec2> {
    let s = poly.iter().map(|v| v.norm()).fold(1.0_f64, f64::max);
    let mut i = 0;
    while poly.len() > 3 && i < poly.len() {
        let n = poly.len();
        let (a, b, c) = (poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]);
        if (b - a).perp(&(c - b)).abs() <= 1e-9 * s * s {
            poly.remove(i);
            i = 0;
        } else {
            i += 1;
        }
    }
    poly
}

/// A shadow polygon that is not a valid region (a defect of the construction, reported rather
/// than dropped).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the shadow of obstacle \"{obstacle}\" is not a valid region")]
pub struct ShadowError {
    /// The obstacle's name.
    pub obstacle: String,
    /// Why the polygon was refused.
    pub source: PolygonError,
}

/// One NLoS region per obstacle whose shadow from `sensor` reaches the floor, named
/// `shadow-<obstacle name>`, each with path loss `loss`.
pub fn derive_regions(
    sensor: Vec2,
    obstacles: &[ConvexPolygon2],
    names: &[String],
    floor: &Floor,
    loss: PathLoss,
) -> Result<Vec<Region>, ShadowError> {
    let mut regions = Vec::new();
    for (o, name) in obstacles.iter().zip(names) {
        if let Some(poly) = shadow(sensor, o, floor) {
            let region = Region::new(format!("shadow-{name}"), poly, loss, false)
                .map_err(|source| ShadowError { obstacle: name.clone(), source })?;
            regions.push(region);
        }
    }
    Ok(regions)
}

/// Side of the grid cells [`probe_grid`] lays over a floor, metres.
pub const PROBE_CELL_M: f64 = 0.1;

/// The number of [`PROBE_CELL_M`] cells along each side of `floor` (at least 1).
pub fn probe_grid(floor: &Floor) -> (usize, usize) {
    let s = floor.size() / PROBE_CELL_M;
    (s.x.ceil().max(1.0) as usize, s.y.ceil().max(1.0) as usize)
}

/// How well NLoS regions match the ray casts on a grid of probe points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agreement {
    /// Probe points (cell centres of the grid, outside every obstacle).
    pub probes: usize,
    /// Probes the ray casts call NLoS.
    pub nlos: usize,
    /// Probes where "inside an NLoS region" differs from the ray cast.
    pub disagreements: usize,
}

/// Compares the NLoS label from `regions` (inside a region with `los == false`) with
/// [`line_of_sight`] at the centres of a `nx` by `ny` grid of cells over `floor`, skipping
/// points inside obstacles.
pub fn agreement(
    sensor: Vec2,
    regions: &[Region],
    obstacles: &[ConvexPolygon2],
    floor: &Floor,
    nx: usize,
    ny: usize,
) -> Agreement {
    let mut a = Agreement { probes: 0, nlos: 0, disagreements: 0 };
    let size = floor.size();
    for i in 0..nx {
        for j in 0..ny {
            let z = floor.min + Vec2::new(size.x * (i as f64 + 0.5) / nx as f64, size.y * (j as f64 + 0.5) / ny as f64);
            if obstacles.iter().any(|o| o.contains(z)) {
                continue;
            }
            let blocked = !line_of_sight(sensor, z, obstacles);
            let in_region = regions.iter().find(|r| point_in_simple_polygon(&r.vertices, z)).is_some_and(|r| !r.los);
            a.probes += 1;
            a.nlos += usize::from(blocked);
            a.disagreements += usize::from(blocked != in_region);
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::Xoshiro256PlusPlus;
    use rand::{RngExt, SeedableRng};

    fn factory() -> Scenario {
        Scenario::load("factory").unwrap()
    }

    #[test]
    fn ray_cast_sees_past_and_into_a_box() {
        let o = [ConvexPolygon2::rectangle(Vec2::new(5.0, 0.0), Vec2::new(2.0, 2.0), 0.0).unwrap()];
        let s = Vec2::zeros();
        assert!(!line_of_sight(s, Vec2::new(8.0, 0.0), &o));
        assert!(!line_of_sight(s, Vec2::new(5.0, 0.5), &o), "inside the obstacle is NLoS");
        assert!(line_of_sight(s, Vec2::new(3.5, 0.0), &o), "in front of it");
        assert!(line_of_sight(s, Vec2::new(8.0, 3.0), &o), "beside it");
        // The shadow of a box seen head-on: the box and the wedge behind it.
        let floor = Floor { min: Vec2::new(-1.0, -5.0), max: Vec2::new(10.0, 5.0) };
        let sh = shadow(s, &o[0], &floor).unwrap();
        assert!(point_in_simple_polygon(&sh, Vec2::new(9.0, 0.0)));
        assert!(point_in_simple_polygon(&sh, Vec2::new(5.0, 0.0)));
        assert!(!point_in_simple_polygon(&sh, Vec2::new(3.9, 0.0)));
        // The wedge at x = 10 spans y in +-10 * 1/4 (rays through (4, +-1)), cut by the floor at 5.
        assert!(point_in_simple_polygon(&sh, Vec2::new(9.99, 2.4)));
        assert!(!point_in_simple_polygon(&sh, Vec2::new(9.99, 2.6)));
    }

    /// A sensor on the line of an obstacle's edge, and a floor corner on a silhouette ray: the
    /// shadows are still valid regions and agree with the ray casts.
    #[test]
    fn grazing_geometry_gives_valid_regions() {
        let o = [ConvexPolygon2::rectangle(Vec2::new(3.0, 0.5), Vec2::new(2.0, 1.0), 0.0).unwrap()];
        let floor = Floor { min: Vec2::new(-1.0, -1.0), max: Vec2::new(10.0, 5.0) };
        let loss = PathLoss { beta: 1e-4, alpha: 3.0 };
        // (0, 0) is on the line of the bottom edge; seen from (-1, -1) the ray through (2, 1)
        // reaches the corner (10, 5) exactly.
        for s in [Vec2::new(0.0, 0.0), Vec2::new(-1.0, -1.0) + Vec2::new(1e-12, 0.0), Vec2::new(-0.5, 2.0)] {
            let regions = derive_regions(s, &o, &["box".to_string()], &floor, loss).unwrap();
            assert_eq!(regions.len(), 1);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
            for _ in 0..5000 {
                let z = floor.min + Vec2::new(rng.random::<f64>() * 11.0, rng.random::<f64>() * 6.0);
                assert_eq!(!line_of_sight(s, z, &o), point_in_simple_polygon(&regions[0].vertices, z), "{s:?} {z:?}");
            }
        }
        assert_eq!(
            drop_straight_vertices(vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(2.0, 0.0),
                Vec2::new(2.0, 1.0)
            ])
            .len(),
            3
        );
    }

    /// Derived regions agree with direct ray casts at every one of 20 000 random probe points per
    /// sensor on the factory floor. (A probe exactly on a silhouette ray, where the ray grazes a
    /// vertex, may disagree; random probes land there with probability zero.)
    #[test]
    fn derived_regions_agree_with_ray_casts_at_random_probes() {
        let sc = factory();
        let floor = Floor::of_scenario(&sc);
        let loss = PathLoss { beta: 1e-4, alpha: 3.0 };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        for sensor in &sc.mission.sensors {
            let regions = derive_regions(sensor.position, &sc.obstacles, &sc.obstacle_names, &floor, loss).unwrap();
            assert_eq!(regions.len(), sc.obstacles.len(), "every obstacle casts a shadow on the floor");
            let (mut nlos, mut checked) = (0, 0);
            for _ in 0..20_000 {
                let z =
                    floor.min + Vec2::new(rng.random::<f64>() * floor.size().x, rng.random::<f64>() * floor.size().y);
                let blocked = !line_of_sight(sensor.position, z, &sc.obstacles);
                let in_region = regions.iter().any(|r| point_in_simple_polygon(&r.vertices, z));
                checked += 1;
                nlos += usize::from(blocked);
                assert_eq!(blocked, in_region, "sensor {} at probe {z:?}", sensor.name);
            }
            assert!(nlos > checked / 50, "the probes reach the shadows ({nlos} of {checked})");
        }
    }

    /// On a grid, s2's derived shadows agree everywhere; the scenario's hand-drawn region, which
    /// covers only the machine's shadow up to y = 8, does not.
    #[test]
    fn grid_agreement_is_complete_for_derived_and_not_for_a_partial_map() {
        let sc = factory();
        let floor = Floor::of_scenario(&sc);
        let s2 = &sc.mission.sensors[1];
        let derived = derive_regions(s2.position, &sc.obstacles, &sc.obstacle_names, &floor, s2.default_loss).unwrap();
        let a = agreement(s2.position, &derived, &sc.obstacles, &floor, 120, 60);
        assert_eq!(a.disagreements, 0, "{a:?}");
        assert!(a.nlos > 0);
        let b = agreement(s2.position, &s2.regions, &sc.obstacles, &floor, 120, 60);
        assert!(b.disagreements > 0, "{b:?}");
    }
}
