//! One validation of a polygon (issue 23, finding 4): the schema crate's check, which a client
//! may run before sending, and the daemon's polygon type accept exactly the same vertex lists,
//! and refuse the others naming the same vertex. Before, 1 nm polygons passed the schema crate
//! and were refused by the daemon, naming vertex 0.

use cldnav::model::geometry::{ConvexPolygon2, PolygonError, Vec2};
use cldnav_schema::validate::{check_convex, PolygonIssue};
use proptest::prelude::*;

/// What the daemon's polygon type says, in the schema's terms.
fn daemon(vertices: &[[f64; 2]]) -> Result<(), PolygonIssue> {
    let v: Vec<Vec2> = vertices.iter().map(|p| Vec2::new(p[0], p[1])).collect();
    ConvexPolygon2::new(&v).map(|_| ()).map_err(|e| match e {
        PolygonError::NotConvex(i) => PolygonIssue::NotConvex(i),
        PolygonError::Degenerate(i) => PolygonIssue::Degenerate(i),
        other => panic!("finite vertices, at least 3: {other}"),
    })
}

/// A polygon of `n` vertices on a circle of `radius` about `centre`, each turned by a jitter of
/// up to `jitter` of its angular step (a jitter above 0.5 can break convexity or repeat a vertex).
fn polygon(n: usize, radius: f64, centre: [f64; 2], start: f64, jitter: &[f64]) -> Vec<[f64; 2]> {
    let step = std::f64::consts::TAU / n as f64;
    (0..n)
        .map(|i| {
            let a = start + step * (i as f64 + jitter[i % jitter.len()]);
            [centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4000))]

    #[test]
    fn the_schema_crate_and_the_daemon_agree_on_every_polygon(
        n in 3usize..=16,
        log_radius in -12.0f64..3.0,
        centre in prop::array::uniform2(prop_oneof![Just(0.0), -10.0f64..10.0, -5e5f64..5e5]),
        start in 0.0f64..6.3,
        jitter in prop::collection::vec(prop_oneof![Just(0.0), -0.3f64..0.3, -1.2f64..1.2], 1..4),
        reverse in any::<bool>(),
    ) {
        let mut v = polygon(n, 10f64.powf(log_radius), centre, start, &jitter);
        if reverse {
            v.reverse();
        }
        prop_assert_eq!(check_convex(&v), daemon(&v), "vertices {:?}", v);
    }
}

#[test]
fn a_one_nanometre_square_is_judged_alike() {
    for centre in [[0.0, 0.0], [5.0, 5.0], [3.0e5, -2.0e5]] {
        for r in [1e-9, 2e-9, 1e-8, 1e-6] {
            let v = polygon(4, r, centre, 0.3, &[0.0]);
            assert_eq!(check_convex(&v), daemon(&v), "radius {r} at {centre:?}: {v:?}");
        }
    }
}
