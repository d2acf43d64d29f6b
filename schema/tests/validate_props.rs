//! Property tests of the sample validation (issue 13): random samples never make validation
//! panic; valid ones (convex polygons of any size, anywhere within the coordinate bound) pass;
//! each corrupted field is named in the error.
//!
//! Cases per property: 256 (about a second in all); `PROPTEST_CASES=100000 cargo test -p
//! cldnav-schema --test validate_props` runs longer.

use cldnav_schema::validate::{self, InputError, PolygonIssue};
use cldnav_schema::{ObstacleSample, StateSample, MAX_COORDINATE, MAX_OBSTACLES, MAX_VERTICES};
use iceoryx2::prelude::PlacementDefault;
use proptest::prelude::*;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256);
    ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() }
}

fn empty_obstacles() -> Box<ObstacleSample> {
    let mut b = Box::<std::mem::MaybeUninit<ObstacleSample>>::new_uninit();
    // SAFETY: placement_default initialises every field of the uninitialised allocation.
    unsafe {
        ObstacleSample::placement_default(b.as_mut_ptr().cast());
        b.assume_init().assume_init()
    }
}

/// Any f64 bit pattern (NaN, infinities, subnormals included), or an ordinary number.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![any::<u64>().prop_map(f64::from_bits), -2e6..2e6_f64, Just(f64::NAN), Just(5e-324)]
}

/// A convex polygon: 3 to 16 vertices on an ellipse in angle order, of size 1 cm to 100 m,
/// centred anywhere within the coordinate bound, either orientation.
fn convex_polygon() -> impl Strategy<Value = Vec<[f64; 2]>> {
    (
        3..=MAX_VERTICES,
        -9e5..9e5_f64,
        -9e5..9e5_f64,
        prop_oneof![0.01..0.1_f64, 0.1..10.0_f64, 10.0..100.0_f64],
        0.3..1.0_f64,
        0.0..std::f64::consts::TAU,
        any::<bool>(),
        proptest::collection::vec(-0.3..0.3_f64, MAX_VERTICES),
    )
        .prop_map(|(n, cx, cy, radius, aspect, turn, clockwise, jitter)| {
            let step = std::f64::consts::TAU / n as f64;
            let (s, c) = turn.sin_cos();
            let mut v: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    let t = (k as f64 + jitter[k]) * step;
                    let (x, y) = (radius * t.cos(), aspect * radius * t.sin());
                    [cx + c * x - s * y, cy + s * x + c * y]
                })
                .collect();
            if clockwise {
                v.reverse();
            }
            v
        })
}

fn sample_of(polygons: &[Vec<[f64; 2]>]) -> Box<ObstacleSample> {
    let mut o = empty_obstacles();
    o.fill(polygons).expect("within the capacities");
    o
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_states_never_panic_and_are_refused_exactly_when_a_number_is_bad(
        pose in [any_f64(), any_f64(), any_f64()],
        control in [any_f64(), any_f64()],
        epoch in any::<u64>(), sequence in any::<u64>(), stamp_ns in any::<u64>(),
    ) {
        let s = StateSample { epoch, sequence, stamp_ns, pose, control };
        let usable = |v: &[f64]| v.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE);
        match validate::state(&s) {
            Ok(()) => prop_assert!(usable(&pose) && usable(&control)),
            Err(InputError::NotFinite { field } | InputError::OutOfRange { field }) => {
                let expected = if usable(&pose) { "state.control" } else { "state.pose" };
                prop_assert_eq!(field, expected);
            }
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

    #[test]
    fn random_bytes_never_make_obstacle_validation_panic(
        count in prop_oneof![0..=MAX_OBSTACLES as u32 + 2, any::<u32>()],
        vertex_counts in proptest::collection::vec(prop_oneof![0..=MAX_VERTICES as u32 + 2, any::<u32>()], 4),
        bits in proptest::collection::vec(any::<u64>(), 4 * MAX_VERTICES * 2),
    ) {
        let mut o = empty_obstacles();
        o.count = count;
        for (i, p) in o.polygons.iter_mut().take(4).enumerate() {
            p.vertex_count = vertex_counts[i];
            for (j, v) in p.vertices.iter_mut().enumerate() {
                let k = (i * MAX_VERTICES + j) * 2;
                *v = [f64::from_bits(bits[k]), f64::from_bits(bits[k + 1])];
            }
        }
        let _ = validate::obstacles(&o);
        for p in o.polygons.iter().take(4) {
            let _ = validate::check_convex(p.used());
        }
    }

    #[test]
    fn convex_polygons_pass_anywhere_and_at_any_size(polygons in proptest::collection::vec(convex_polygon(), 0..8)) {
        prop_assert_eq!(validate::obstacles(&sample_of(&polygons)), Ok(()));
    }

    #[test]
    fn each_corrupted_field_is_named(
        polygons in proptest::collection::vec(convex_polygon(), 1..6),
        pick in any::<prop::sample::Index>(),
        vertex in any::<prop::sample::Index>(),
        damage in 0..6_u8,
    ) {
        let mut o = sample_of(&polygons);
        let i = pick.index(polygons.len());
        let n = polygons[i].len();
        let j = vertex.index(n);
        match damage {
            0 | 1 => {
                o.polygons[i].vertices[j][usize::from(damage)] = [f64::NAN, f64::INFINITY][usize::from(damage)];
                let field = format!("obstacles[{i}].vertices[{j}]");
                prop_assert_eq!(validate::obstacles(&o), Err(InputError::NotFinite { field }));
            }
            2 => {
                o.polygons[i].vertices[j][1] = 2.0 * MAX_COORDINATE;
                let field = format!("obstacles[{i}].vertices[{j}]");
                prop_assert_eq!(validate::obstacles(&o), Err(InputError::OutOfRange { field }));
            }
            3 => {
                // A repeated vertex.
                o.polygons[i].vertices[(j + 1) % n] = o.polygons[i].vertices[j];
                let refused = validate::obstacles(&o);
                prop_assert!(
                    matches!(refused, Err(InputError::BadPolygon { obstacle, issue: PolygonIssue::Degenerate(_) }) if obstacle == i),
                    "{:?}", refused
                );
            }
            4 => {
                o.polygons[i].vertex_count = (MAX_VERTICES + 1 + j) as u32;
                prop_assert_eq!(
                    validate::obstacles(&o),
                    Err(InputError::TooManyVertices { obstacle: i, count: MAX_VERTICES + 1 + j })
                );
            }
            _ => {
                o.count = (MAX_OBSTACLES + 1 + j) as u32;
                prop_assert_eq!(validate::obstacles(&o), Err(InputError::TooManyObstacles(MAX_OBSTACLES + 1 + j)));
            }
        }
    }
}
