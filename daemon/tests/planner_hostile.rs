//! Property tests of the planner on hostile but valid input (issue 13): obstacles touching the
//! footprint (gap 0, 1e-12 m, exactly d_min, any heading), nested obstacles, tiny (sub-mm) and
//! huge (100 m) ones, a robot inside an obstacle, site coordinates around 5e5 m, every scheme.
//!
//! Whatever the input, a replan returns (never panics) a plan of the horizon's shape with finite
//! numbers and controls inside the box, and its status is true: `Ok`/`Degraded` only with every
//! step at least `verify::required_clearance(d_min, clearance now)` clear, `InCollision` exactly
//! when the footprint touches or overlaps an obstacle at the measured state.
//!
//! Case counts are set per property so the file runs in about half a minute in the debug
//! profile; `CLDNAV_PROPTEST_CASES=N` runs N cases per property instead (a longer hunt:
//! `CLDNAV_PROPTEST_CASES=2000 cargo test -p cldnav --test planner_hostile --locked`).

use cldnav::model::channel::Region;
use cldnav::model::geometry::{ConvexPolygon2, Vec2};
use cldnav::model::motion::ObstacleTrack;
use cldnav::planner::scheme::Scheme;
use cldnav::planner::verify::{required_clearance, verify};
use cldnav::planner::{PlanOutcome, PlanStatus, Planner, RobotState, Snapshot, WarmStart, CONTACT_TOLERANCE};
use cldnav::scenario::Scenario;
use proptest::prelude::*;

fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("CLDNAV_PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(default);
    ProptestConfig { cases: n, failure_persistence: None, ..ProptestConfig::default() }
}

fn factory(scheme: Scheme) -> Scenario {
    let mut sc = Scenario::load("factory").expect("the built-in scenario is valid");
    sc.mission.scheme = scheme;
    sc
}

/// The scenario moved by `offset`: obstacles, reference, sensors and their regions. A polygon
/// the validation refuses at the new coordinates is left out (issue 13, finding 6: the
/// convexity tolerance grows with the distance from the origin).
fn shifted(mut sc: Scenario, offset: Vec2) -> Scenario {
    let moved = |vs: &[Vec2]| vs.iter().map(|v| v + offset).collect::<Vec<_>>();
    sc.obstacles = sc.obstacles.iter().filter_map(|o| ConvexPolygon2::new(&moved(o.vertices())).ok()).collect();
    sc.mission.reference.iter_mut().for_each(|p| *p += offset);
    for s in &mut sc.mission.sensors {
        s.position += offset;
        s.regions = s
            .regions
            .iter()
            .filter_map(|r| Region::new(r.name.clone(), moved(&r.vertices), r.loss, r.los).ok())
            .collect();
    }
    sc.start[0] += offset.x;
    sc.start[1] += offset.y;
    sc
}

/// A polygon from body-frame corners of the robot at `pose` (`None` if validation refuses it).
fn in_body(pose: [f64; 3], corners: &[(f64, f64)]) -> Option<ConvexPolygon2> {
    let (s, c) = pose[2].sin_cos();
    let pts: Vec<Vec2> =
        corners.iter().map(|&(x, y)| Vec2::new(pose[0] + c * x - s * y, pose[1] + s * x + c * y)).collect();
    ConvexPolygon2::new(&pts).ok()
}

fn scheme() -> impl Strategy<Value = Scheme> {
    prop::sample::select(Scheme::ALL.to_vec())
}

/// Plans once and checks every invariant; returns the outcome and the clearance at the start.
fn plan_and_check(
    sc: &Scenario,
    state: RobotState,
    obstacles: &[ConvexPolygon2],
) -> Result<(PlanOutcome, f64), TestCaseError> {
    let m = &sc.mission;
    let ledger = m.empty_ledger();
    let snap = Snapshot::new(state, obstacles, m, &ledger);
    let out = Planner::new().plan(&snap, &mut WarmStart::default());
    let h = m.settings.horizon;
    prop_assert!(!matches!(out.status, PlanStatus::BadInput(_)), "valid input refused: {:?}", out.status);
    prop_assert_eq!(out.plan.states.len(), h + 1);
    prop_assert_eq!(out.plan.controls.len(), h);
    prop_assert_eq!(out.plan.clearance.len(), h);
    prop_assert!(out.plan.states.iter().flatten().all(|v| v.is_finite()), "{:?}", out.plan.states);
    let lim = &m.robot.limits;
    for u in &out.plan.controls {
        for i in 0..2 {
            prop_assert!(u[i] >= lim.min[i] - 1e-9 && u[i] <= lim.max[i] + 1e-9, "control {u:?} outside the box");
        }
    }
    let pose = state.pose;
    let now =
        verify(&m.robot, &[pose, pose], &[[0.0, 0.0]], m.settings.step_s, &ObstacleTrack::all_fixed(obstacles), 0.0)
            .clearance[0];
    let again = verify(
        &m.robot,
        &out.plan.states,
        &out.plan.controls,
        m.settings.step_s,
        &ObstacleTrack::all_fixed(obstacles),
        0.0,
    )
    .clearance;
    prop_assert_eq!(&again, &out.plan.clearance, "the published clearance is the exact one");
    let colliding = now <= CONTACT_TOLERANCE;
    prop_assert_eq!(out.status == PlanStatus::InCollision, colliding, "status {:?}, clearance now {}", out.status, now);
    if matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded) {
        // d_min, or for a robot already inside it its clearance now less the between-step
        // check's resolution (`verify::required_clearance`).
        let floor = required_clearance(m.settings.d_min, now);
        prop_assert!(
            out.plan.clearance.iter().all(|c| *c >= floor),
            "verified plan below {floor}: {:?}",
            out.plan.clearance
        );
    }
    if out.status == PlanStatus::InCollision && state.control[0] == 0.0 {
        // Starting at rest, the recovery plan never goes deeper than the robot is now.
        prop_assert!(
            out.plan.clearance.iter().all(|c| *c >= now - 1e-9),
            "deeper: {now} then {:?}",
            out.plan.clearance
        );
    }
    Ok((out, now))
}

proptest! {
    #![proptest_config(cases(200))]

    /// A box flush with the footprint's front edge (gap 0 or 1e-12: contact), or exactly d_min
    /// ahead, at any heading, anywhere on the floor.
    #[test]
    fn touching_obstacles(
        scheme in scheme(),
        x in 1.0..19.0f64, y in 1.0..9.0f64, theta in -3.2..3.2f64,
        gap in prop::sample::select(vec![0.0, 1e-12, 0.1]),
        length in 0.05..3.0f64, half_width in 0.05..1.0f64, lateral in -0.19..0.19f64,
    ) {
        let sc = factory(scheme);
        let pose = [x, y, theta];
        let x0 = 0.3 + gap;
        let obstacle = in_body(pose, &[(x0, lateral - half_width), (x0 + length, lateral - half_width), (x0 + length, lateral + half_width), (x0, lateral + half_width)]);
        let Some(obstacle) = obstacle else { return Ok(()) };
        let state = RobotState { pose, control: [0.0, 0.0], time_s: 0.0 };
        let (out, now) = plan_and_check(&sc, state, &[obstacle])?;
        if gap < 1e-9 {
            prop_assert_eq!(out.status, PlanStatus::InCollision, "touching (clearance {}) is contact", now);
        } else {
            prop_assert!(out.status != PlanStatus::InCollision);
        }
    }

    /// Random scenes on the factory floor: the factory's obstacles plus tiny triangles, huge
    /// boxes, an obstacle nested inside another, boxes overlapping the robot, a goal inside an
    /// obstacle, any control.
    #[test]
    fn random_scenes(
        scheme in scheme(),
        x in 0.5..19.5f64, y in 0.5..9.5f64, theta in -3.2..3.2f64,
        v in -0.5..1.5f64, psi in -2.0..2.0f64,
        tiny in prop::collection::vec((0.0..20.0f64, 0.0..10.0f64, 1e-4..2e-3f64), 0..3),
        huge in prop::option::weighted(0.25, (-60.0..80.0f64, -60.0..70.0f64, 0.0..1.6f64)),
        nested in prop::option::weighted(0.5, (0.0..20.0f64, 0.0..10.0f64, 0.3..3.0f64, 0.1..0.9f64)),
        overlap in prop::option::weighted(0.3, (-0.5..0.5f64, -0.4..0.4f64, 0.05..0.8f64)),
        goal_inside in prop::option::weighted(0.2, 0..8usize),
    ) {
        let mut sc = factory(scheme);
        if let Some(k) = goal_inside {
            // The goal (the reference's last point) inside one of the factory's obstacles.
            let inside = sc.obstacles[k % sc.obstacles.len()].centroid();
            if let Some(goal) = sc.mission.reference.last_mut() {
                *goal = inside;
            }
        }
        let pose = [x, y, theta];
        let mut obstacles = sc.obstacles.clone();
        for (cx, cy, r) in tiny {
            let c = Vec2::new(cx, cy);
            obstacles.extend(ConvexPolygon2::new(&[0.3f64, 2.4, 4.4].map(|a| c + Vec2::new(a.cos(), a.sin()) * r)).ok());
        }
        if let Some((cx, cy, angle)) = huge {
            obstacles.extend(ConvexPolygon2::rectangle(Vec2::new(cx, cy), Vec2::new(100.0, 100.0), angle).ok());
        }
        if let Some((cx, cy, size, inner)) = nested {
            let c = Vec2::new(cx, cy);
            obstacles.extend(ConvexPolygon2::rectangle(c, Vec2::new(size, size), 0.3).ok());
            obstacles.extend(ConvexPolygon2::rectangle(c, Vec2::new(size * inner, size * inner), 1.1).ok());
        }
        if let Some((bx, by, s)) = overlap {
            obstacles.extend(in_body(pose, &[(bx - s, by - s), (bx + s, by - s), (bx + s, by + s), (bx - s, by + s)]));
        }
        obstacles.truncate(64);
        let state = RobotState { pose, control: [v, psi], time_s: 0.0 };
        plan_and_check(&sc, state, &obstacles)?;
    }

    /// The factory moved to site coordinates around 5e5 m (what validation accepts there), the
    /// robot near its start or in front of an obstacle it touches.
    #[test]
    fn far_from_the_origin(
        scheme in scheme(),
        ox in 4e5..6e5f64, oy in -2e5..2e5f64,
        dx in 0.0..15.0f64, dy in -3.0..3.0f64, theta in -3.2..3.2f64,
        touch in any::<bool>(),
    ) {
        let sc = shifted(factory(scheme), Vec2::new(ox, oy));
        let pose = [sc.start[0] + dx, sc.start[1] + dy, theta];
        let mut obstacles = sc.obstacles.clone();
        if touch {
            let wall = in_body(pose, &[(0.3, -20.0), (40.3, -20.0), (40.3, 20.0), (0.3, 20.0)]);
            prop_assert!(wall.is_some(), "a 40 m box is valid at {pose:?}");
            obstacles.extend(wall);
        }
        let state = RobotState { pose, control: [0.0, 0.0], time_s: 0.0 };
        let (out, _) = plan_and_check(&sc, state, &obstacles)?;
        if touch {
            prop_assert_eq!(out.status, PlanStatus::InCollision);
        }
    }
}
