//! The planner with moving obstacles: admission of the motions, a box crossing the robot's
//! path (the predicting plan keeps `d_min` to the predicted mover at every step and between the
//! steps; the plan made as if the box stood still does not), static motions changing nothing,
//! and trace replay staying exact with movers.

use cldnav::model::geometry::{ConvexPolygon2, Vec2};
use cldnav::model::motion::{ObstacleMotion, ObstacleTrack};
use cldnav::planner::scheme::Scheme;
use cldnav::planner::verify::verify;
use cldnav::planner::{PlanOutcome, PlanStatus, Planner, RobotState, Snapshot, WarmStart};
use cldnav::scenario::Scenario;
use cldnav::trace::{read, ConfigRecord, SolveRecord, TraceWriter};

fn factory() -> Scenario {
    let mut sc = Scenario::load("factory").expect("the built-in scenario is valid");
    // These tests are about the plans, not the machine: with the wall-clock deadline a loaded
    // machine (the test command runs tests in parallel) can cut a replan short and change them.
    sc.mission.settings.deadline = cldnav::planner::settings::Deadline::Off;
    sc
}

fn plan(
    sc: &Scenario,
    state: RobotState,
    obstacles: &[ConvexPolygon2],
    motions: &[ObstacleMotion],
    t_obs: f64,
) -> PlanOutcome {
    let ledger = sc.mission.empty_ledger();
    let snap = Snapshot::new(state, obstacles, &sc.mission, &ledger).with_motions(motions, t_obs);
    Planner::new().plan(&snap, &mut WarmStart::default())
}

fn reason(out: &PlanOutcome) -> String {
    match &out.status {
        PlanStatus::BadInput(r) => r.clone(),
        other => panic!("expected BadInput, got {other:?}"),
    }
}

#[test]
fn bad_motions_are_bad_input_naming_the_field() {
    let sc = factory();
    let state = sc.start_state();
    let fast = ObstacleMotion { velocity: Vec2::new(31.0, 0.0), ..ObstacleMotion::STATIC };
    let n = sc.obstacles.len();
    let r = reason(&plan(&sc, state, &sc.obstacles, &[ObstacleMotion::STATIC], 0.0));
    assert!(r.contains("motions has 1 entries for") && r.contains(&format!("{n} obstacles")), "{r}");
    let mut motions = vec![ObstacleMotion::STATIC; n];
    for (m, field) in [
        (ObstacleMotion { velocity: Vec2::new(f64::NAN, 0.0), ..ObstacleMotion::STATIC }, "`vx`"),
        (ObstacleMotion { velocity: Vec2::new(0.0, f64::INFINITY), ..ObstacleMotion::STATIC }, "`vy`"),
        (ObstacleMotion { yaw_rate: f64::NAN, ..ObstacleMotion::STATIC }, "`yaw_rate`"),
        (ObstacleMotion { yaw_rate: 10.5, ..ObstacleMotion::STATIC }, "`yaw_rate`"),
        (ObstacleMotion { growth: -0.5, ..ObstacleMotion::STATIC }, "`growth`"),
        (fast, "speed"),
    ] {
        motions[2] = m;
        let r = reason(&plan(&sc, state, &sc.obstacles, &motions, 0.0));
        assert!(r.starts_with("motions[2]: ") && r.contains(field), "{field}: {r}");
    }
    let r = reason(&plan(&sc, state, &sc.obstacles, &[], f64::NAN));
    assert!(r.contains("obstacles_time_s"), "{r}");
}

#[test]
fn static_motions_change_nothing() {
    let sc = factory();
    let state = sc.start_state();
    let plain = plan(&sc, state, &sc.obstacles, &[], state.time_s);
    // Explicit all-static motions, sampled at another time: the same plan, bit for bit.
    let still = vec![ObstacleMotion::STATIC; sc.obstacles.len()];
    let same = plan(&sc, state, &sc.obstacles, &still, state.time_s - 0.7);
    assert_eq!(plain.plan, same.plan);
    assert_eq!(plain.status, same.status);
}

/// The crossing: the robot at the factory start, nothing else on the floor but a 1 m box 3.5 m
/// to the left of its path at x = 4, driving across it at 1 m/s: it crosses the path about
/// when a robot driving on at cruise speed gets there.
fn crossing() -> (Scenario, RobotState, Vec<ConvexPolygon2>, Vec<ObstacleMotion>) {
    let mut sc = factory();
    sc.mission.scheme = Scheme::Cld;
    let state = RobotState { pose: [1.0, 5.0, 0.0], control: [0.8, 0.0], time_s: 10.0 };
    let mover = ConvexPolygon2::rectangle(Vec2::new(4.0, 8.5), Vec2::new(1.0, 1.0), 0.0).unwrap();
    let motion = ObstacleMotion { velocity: Vec2::new(0.0, -1.0), ..ObstacleMotion::STATIC };
    (sc, state, vec![mover], vec![motion])
}

#[test]
fn the_predicting_planner_keeps_d_min_to_a_crossing_box_at_and_between_the_steps() {
    let (sc0, state, obstacles, motions) = crossing();
    for scheme in Scheme::ALL {
        let mut sc = sc0.clone();
        sc.mission.scheme = scheme;
        let st = &sc.mission.settings;
        let (robot, dt, h) = (&sc.mission.robot, st.step_s, st.horizon);
        // The obstacles were sampled 0.1 s before the state.
        let moving: Vec<ObstacleTrack> = vec![ObstacleTrack::new(&obstacles[0], motions[0], 0.1, dt, h)];
        let predicted = plan(&sc, state, &obstacles, &motions, state.time_s - 0.1);
        assert!(matches!(predicted.status, PlanStatus::Ok | PlanStatus::Degraded), "{scheme}: {:?}", predicted.status);
        let p = &predicted.plan;
        let v = verify(robot, &p.states, &p.controls, dt, &moving, st.d_min);
        assert!(v.passed(), "{scheme}: steps {:?} intervals {:?}", v.failing_steps, v.failing_intervals);

        // The same box taken as standing where it is: a different plan, and one that breaks
        // d_min against the box as it really moves.
        let blind = plan(&sc, state, &obstacles, &[], state.time_s);
        assert_ne!(blind.plan.states, p.states, "{scheme}");
        let b = &blind.plan;
        let vb = verify(robot, &b.states, &b.controls, dt, &moving, st.d_min);
        assert!(!vb.passed(), "{scheme}: the plan that ignores the motion meets the box");
        assert!(vb.min_clearance() < st.d_min, "{scheme}: {}", vb.min_clearance());
    }
}

#[test]
fn replay_is_exact_with_movers() {
    let (sc, mut state, obstacles, motions) = crossing();
    let m = &sc.mission;
    let mut planner = Planner::new();
    let mut warm = WarmStart::default();
    let ledger = m.empty_ledger();
    let mut recs = Vec::new();
    for i in 0..6 {
        // Perception samples the box every step, 0.05 s before the state, where it then is.
        let t_obs = state.time_s - 0.05;
        let now: Vec<ConvexPolygon2> = obstacles.iter().map(|o| motions[0].predict(o, t_obs - 10.0)).collect();
        let before = warm.state();
        let snap = Snapshot::new(state, &now, m, &ledger).with_motions(&motions, t_obs);
        let outcome = planner.plan(&snap, &mut warm);
        let u = outcome.plan.controls[0];
        recs.push(SolveRecord {
            plan_sequence: i + 1,
            state_sequence: i + 1,
            stamp_ns: 1_000_000_000 + i * 200_000_000,
            config_version: 1,
            state: Some(state),
            obstacles: now,
            motions: motions.clone(),
            obstacles_time_s: Some(t_obs),
            ledger: ledger.clone(),
            warm: before,
            warm_controls_from: None,
            brief: cldnav::trace::OutcomeBrief::of(&outcome),
            outcome: Some(outcome),
        });
        state =
            RobotState { pose: m.robot.kinematics.step(state.pose, u, 0.2), control: u, time_s: state.time_s + 0.2 };
    }
    let dir = std::env::temp_dir().join(format!("cldnav-moving-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("movers.mcap");
    let w = TraceWriter::create(&path, 4096).unwrap();
    w.config(ConfigRecord { version: 1, mission: m.clone() });
    for r in &recs {
        assert!(w.solve(r.clone()));
    }
    w.finish().unwrap();
    let t = read(&path).unwrap();
    assert_eq!(t.solves[3].motions, motions);
    let report = cldnav::trace::replay::replay(&t, None);
    assert_eq!(report.replayed, 6);
    assert_eq!(report.max_abs_diff, 0.0, "replay with movers is exact");
    assert_eq!(report.exact, 6, "every plan bit for bit, the regenerated ones too");
    assert_eq!(report.status_changes, 0);
    // Without the motions the same records plan differently: replay does use them.
    let mut blind = t.clone();
    for r in &mut blind.solves {
        r.motions.clear();
    }
    let blind = cldnav::trace::replay::replay(&blind, None);
    assert!(blind.exact < blind.replayed, "{} of {} the same without the motions", blind.exact, blind.replayed);
}

/// Part 3 on a static scene: a robot turning on the spot at 1.5 rad/s swings its front-left
/// corner past the tip of a thin triangle. At both poses it keeps 0.108 m, in between the corner
/// comes within 0.09 m: the step checks pass, the interval fails.
#[test]
fn a_static_dip_between_two_poses_fails_verification() {
    let sc = factory();
    let robot = &sc.mission.robot;
    let corner = robot.footprint.vertices().iter().copied().max_by(|a, b| (a.x + a.y).total_cmp(&(b.x + b.y))).unwrap();
    let (omega, dt) = (1.5, 0.2);
    let mid = corner.y.atan2(corner.x) + omega * dt / 2.0;
    let (out, along) = (Vec2::new(mid.cos(), mid.sin()), Vec2::new(-mid.sin(), mid.cos()));
    let tip = out * (corner.norm() + 0.09);
    let tri = ConvexPolygon2::new(&[tip, tip + 0.5 * out + 0.1 * along, tip + 0.5 * out - 0.1 * along]).unwrap();
    let controls = vec![[0.0, omega]];
    let states = robot.kinematics.rollout([0.0, 0.0, 0.0], &controls, dt);
    let tracks = ObstacleTrack::all_fixed(&[tri]);
    let v = verify(robot, &states, &controls, dt, &tracks, 0.1);
    assert!(v.failing_steps.is_empty() && v.clearance[0] > 0.105, "the pose keeps d_min: {:?}", v.clearance);
    assert_eq!(v.failing_intervals, vec![1]);
    assert!(!v.passed());
    // Turning the other way, the corner swings away from the tip: the interval passes.
    let away = vec![[0.0, -omega]];
    let states = robot.kinematics.rollout([0.0, 0.0, 0.0], &away, dt);
    assert!(verify(robot, &states, &away, dt, &tracks, 0.1).passed());
}

mod random_movers {
    use super::*;
    use proptest::prelude::*;

    fn cases() -> ProptestConfig {
        let n = std::env::var("CLDNAV_PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(12);
        ProptestConfig { cases: n, failure_persistence: None, ..ProptestConfig::default() }
    }

    proptest! {
        #![proptest_config(cases())]

        /// Factory with its obstacles made to move at random (some beyond the ranges), sampled
        /// up to 0.5 s before or after the state: never a panic; out-of-range motions are
        /// BadInput; otherwise a full plan, and an Ok or Degraded plan verifies against the
        /// obstacles as they move, at and between the steps.
        #[test]
        fn random_motions_plan_or_are_refused(
            scheme in prop::sample::select(Scheme::ALL.to_vec()),
            speeds in prop::collection::vec((-2.0f64..2.0, -2.0f64..2.0, -1.0f64..1.0, 0.0f64..0.3), 8),
            bad in prop::option::of((0usize..8, prop::sample::select(vec![f64::NAN, 40.0, -0.2]))),
            lead in -0.5f64..0.5,
        ) {
            let mut sc = factory();
            sc.mission.scheme = scheme;
            let state = sc.start_state();
            let mut motions: Vec<ObstacleMotion> = speeds
                .iter()
                .map(|&(vx, vy, w, g)| ObstacleMotion { velocity: Vec2::new(vx, vy), yaw_rate: w, growth: g })
                .collect();
            motions.resize(sc.obstacles.len(), ObstacleMotion::STATIC);
            if let Some((i, v)) = bad {
                let i = i % motions.len();
                if v < 0.0 { motions[i].growth = v } else { motions[i].velocity.x = v }
            }
            let out = plan(&sc, state, &sc.obstacles, &motions, state.time_s - lead);
            if bad.is_some() {
                prop_assert!(matches!(out.status, PlanStatus::BadInput(_)), "{:?}", out.status);
                return Ok(());
            }
            let st = &sc.mission.settings;
            prop_assert!(!matches!(out.status, PlanStatus::BadInput(_)), "{:?}", out.status);
            prop_assert_eq!(out.plan.states.len(), st.horizon + 1);
            if matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded) {
                let tracks: Vec<ObstacleTrack> = sc
                    .obstacles
                    .iter()
                    .zip(&motions)
                    .map(|(o, m)| ObstacleTrack::new(o, *m, lead, st.step_s, st.horizon))
                    .collect();
                let p = &out.plan;
                let now = verify(&sc.mission.robot, &[p.states[0], p.states[0]], &[[0.0, 0.0]], st.step_s, &tracks, 0.0);
                let floor = st.d_min.min(now.clearance[0]);
                let v = verify(&sc.mission.robot, &p.states, &p.controls, st.step_s, &tracks, floor);
                prop_assert!(v.passed(), "{scheme}: steps {:?} intervals {:?}", v.failing_steps, v.failing_intervals);
            }
        }
    }
}

/// A person about to cross 1.6 m ahead of a robot driving at 0.8 m/s: the `yield` seed is
/// scored, and the published plan keeps `d_min` to the predicted person; a robot with nothing
/// in its way gets no `yield` seed.
#[test]
fn a_crossing_ahead_brings_the_yield_seed() {
    use cldnav::planner::SeedKind;
    let mut sc = factory();
    sc.obstacles.clear();
    let state = RobotState { pose: [5.0, 5.0, 0.0], control: [0.8, 0.0], time_s: 0.0 };
    let person = [ConvexPolygon2::rectangle(Vec2::new(6.9, 7.5), Vec2::new(0.6, 0.6), 0.0).unwrap()];
    let crossing = [ObstacleMotion { velocity: Vec2::new(0.0, -1.2), yaw_rate: 0.0, growth: 0.1 }];
    let out = plan(&sc, state, &person, &crossing, 0.0);
    assert!(out.diagnostics.seeds.iter().any(|(k, _)| *k == SeedKind::Yield), "{:?}", out.diagnostics.seeds);
    assert!(matches!(out.status, PlanStatus::Ok | PlanStatus::Degraded), "{:?}", out.status);
    assert!(out.plan.clearance.iter().all(|c| *c >= sc.mission.settings.d_min), "{:?}", out.plan.clearance);
    let away = [ObstacleMotion { velocity: Vec2::new(0.0, 1.2), yaw_rate: 0.0, growth: 0.1 }];
    let out = plan(&sc, state, &person, &away, 0.0);
    assert!(!out.diagnostics.seeds.iter().any(|(k, _)| *k == SeedKind::Yield), "{:?}", out.diagnostics.seeds);
}
