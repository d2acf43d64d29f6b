//! The perception front on scans cast against known shapes: a moving box's velocity recovered,
//! a wall along the path kept off the path, and hostile scans refused or cleaned, never a panic.

use cldnav_perception::{Perception, PerceptionSettings, Scan, ScanError, SensorPose, StaticMap};
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::{Ray, RayCast};
use parry2d_f64::shape::ConvexPolygon;
use proptest::prelude::*;

const BEAMS: usize = 720;
const INC: f64 = std::f64::consts::TAU / BEAMS as f64;

fn rect(cx: f64, cy: f64, hx: f64, hy: f64) -> Vec<[f64; 2]> {
    vec![[cx - hx, cy - hy], [cx + hx, cy - hy], [cx + hx, cy + hy], [cx - hx, cy + hy]]
}

/// A 720-beam full-turn scan from `pose` against `shapes`, with a deterministic +-`noise`
/// alternating on the ranges (30 m maximum range).
fn cast(pose: SensorPose, shapes: &[Vec<[f64; 2]>], noise: f64) -> Vec<f64> {
    let polys: Vec<ConvexPolygon> = shapes
        .iter()
        .filter_map(|s| ConvexPolygon::from_convex_hull(&s.iter().map(|v| Vector::new(v[0], v[1])).collect::<Vec<_>>()))
        .collect();
    let identity = Pose::new(Vector::ZERO, 0.0);
    (0..BEAMS)
        .map(|i| {
            let a = pose.theta + i as f64 * INC;
            let ray = Ray::new(Vector::new(pose.x, pose.y), Vector::new(a.cos(), a.sin()));
            let hit =
                polys.iter().filter_map(|p| p.cast_ray(&identity, &ray, 30.0, true)).fold(f64::INFINITY, f64::min);
            if hit.is_finite() {
                hit + if i % 2 == 0 { noise } else { -noise }
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

fn scan(ranges: &[f64], stamp_s: f64) -> Scan<'_> {
    Scan { ranges, angle_min: 0.0, angle_increment: INC, range_min: 0.05, range_max: 30.0, stamp_s }
}

fn inside(poly: &[[f64; 2]], q: [f64; 2]) -> bool {
    let n = poly.len();
    (0..n).all(|i| {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) >= 0.0
    })
}

/// A cart (0.8 m x 0.5 m) at 0.5 m/s on a diagonal, scanned at 10 Hz from a robot standing at
/// the origin, beside a wall on the map: after 2 s the cart's published velocity is within
/// 0.1 m/s of the truth on each axis, the wall is never published, and the cart's pieces
/// hold its true shape's vertices to within the range noise.
#[test]
fn a_moving_cart_is_published_with_its_velocity_and_the_mapped_wall_is_not() {
    let wall = rect(0.0, -3.0, 8.0, 0.15);
    let map = StaticMap::new(std::slice::from_ref(&wall)).expect("a convex wall");
    let mut perception = Perception::new(PerceptionSettings::default()).expect("defaults").with_map(map);
    let v = [-0.4, 0.3];
    let pose = SensorPose::default();
    let mut last = None;
    for k in 0..=20 {
        let t = k as f64 * 0.1;
        let cart = rect(4.0 + v[0] * t, -1.0 + v[1] * t, 0.4, 0.25);
        let ranges = cast(pose, &[wall.clone(), cart.clone()], 0.005);
        let out = perception.process(&scan(&ranges, t), pose).expect("a readable scan");
        assert!(out.on_map > 0, "the wall is seen");
        for p in &out.polygons {
            assert!(p.iter().all(|q| q[1] > -2.8), "a piece of the mapped wall: {p:?}");
        }
        last = Some((out, cart));
    }
    let (out, cart) = last.expect("scans ran");
    assert_eq!(out.polygons.len(), 1, "{:?}", out.polygons);
    let m = out.motions[0];
    assert!((m.vx - v[0]).abs() < 0.1 && (m.vy - v[1]).abs() < 0.1, "{m:?}");
    assert!(m.growth > 0.0 && m.growth < 0.6, "{m:?}");
    eprintln!("cart motion after 2 s: {m:?}");
    // The ends of the face the robot sees (the cart's west face; its north face is seen at 2
    // degrees, a beam or two, below the breakpoint detector's incidence) are inside the piece,
    // to within one beam's spacing at that range (3 cm).
    let (c, p) = ([3.2, -0.4], &out.polygons[0]);
    for corner in [cart[0], cart[3]] {
        let toward = [corner[0] + 0.03 * (c[0] - corner[0]).signum(), corner[1] + 0.03 * (c[1] - corner[1]).signum()];
        assert!(inside(p, toward), "{corner:?} not covered by {p:?}");
    }
    assert!(!inside(p, cart[1]), "the far corner is not seen, and not claimed");
}

/// A wall 12 m long 0.6 m beside the robot's path: cut into thin pieces, none reaching the
/// path (the centre line, y = 0).
#[test]
fn a_wall_along_the_path_never_becomes_a_hull_across_it() {
    let wall = rect(5.0, 0.75, 6.0, 0.15);
    let post = rect(6.0, -0.9, 0.2, 0.2);
    let pose = SensorPose::default();
    let ranges = cast(pose, &[wall, post], 0.005);
    let mut perception = Perception::new(PerceptionSettings::default()).expect("defaults");
    let out = perception.process(&scan(&ranges, 0.0), pose).expect("a readable scan");
    assert!(out.polygons.len() >= 2, "{:?}", out.polygons);
    for p in &out.polygons {
        for k in 0..=100 {
            let q = [k as f64 * 0.1, 0.0];
            assert!(!inside(p, q), "{q:?} inside {p:?}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]

    /// Any ranges (NaN, infinite, negative, huge), any layout: refused with a reason or
    /// processed into at most 64 convex polygons of at most 16 vertices.
    #[test]
    fn hostile_scans_are_refused_or_cleaned(
        ranges in prop::collection::vec(prop_oneof![
            Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(-1.0), Just(0.0), Just(1e300),
            0.0f64..40.0,
        ], 0..800),
        angle_min in prop_oneof![Just(f64::NAN), -7.0f64..7.0],
        inc in prop_oneof![Just(0.0), Just(f64::INFINITY), -0.05f64..0.05],
        range_max in prop_oneof![Just(-1.0), 0.5f64..50.0],
        x in prop_oneof![Just(f64::NAN), -1e6f64..1e6],
    ) {
        let mut perception = Perception::new(PerceptionSettings::default()).expect("defaults");
        let s = Scan { ranges: &ranges, angle_min, angle_increment: inc, range_min: 0.05, range_max, stamp_s: 0.0 };
        match perception.process(&s, SensorPose { x, y: 0.0, theta: 0.3 }) {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            Ok(out) => {
                prop_assert!(out.polygons.len() <= 64);
                prop_assert_eq!(out.polygons.len(), out.motions.len());
                for p in &out.polygons {
                    prop_assert!(p.len() <= 16 && p.len() >= 3);
                    prop_assert!(cldnav_schema::validate::check_convex(p).is_ok(), "{:?}", p);
                }
            }
        }
    }
}

#[test]
fn an_unreadable_scan_names_its_field() {
    let mut perception = Perception::new(PerceptionSettings::default()).expect("defaults");
    let r = [1.0; 4];
    let s = Scan { stamp_s: f64::NAN, ..scan(&r, 0.0) };
    assert_eq!(perception.process(&s, SensorPose::default()), Err(ScanError::NotFinite("stamp_s")));
}
