//! A hostile client against a running daemon (issue 13): random bytes over the whole
//! `#[repr(C)]` state, obstacle and control samples, mixed with valid ones, from a seeded
//! generator. The daemon must answer every state it takes (a plan, `BadInput` or `StaleInput`
//! for refused ones), every control request, never exit, and still plan a valid state
//! afterwards.
//!
//! Bounded: `CLDNAV_HOSTILE_ROUNDS` rounds (default 1000, about 2 s here), seed
//! `CLDNAV_HOSTILE_SEED` (default fixed; a failure prints the seed and the round). Longer runs:
//! `CLDNAV_HOSTILE_ROUNDS=5000 cargo test -p cldnav-tests --test daemon_hostile`.

use std::time::{Duration, Instant};

use cldnav_client::schema::{ControlRequest, PlanStatusCode, StateSample};
use cldnav_client::{control_request, Client};
use cldnav_tests::{unique_prefix, Daemon, Rng};

const START: [f64; 3] = [1.0, 5.0, 0.0];

/// The smallest random obstacle's size (metres).
const SMALLEST_OBSTACLE_M: f64 = 2e-4;

/// The factory scene's obstacles (the daemon's built-in scene).
fn factory_obstacles() -> Vec<Vec<[f64; 2]>> {
    vec![
        vec![[3.4, 4.7], [4.6, 4.7], [4.6, 5.7], [3.4, 5.7]],
        vec![[6.8, 4.2], [8.0, 4.0], [7.4, 5.3]],
        vec![[10.6, 2.2], [11.6, 2.2], [11.6, 2.8], [10.6, 2.8]],
    ]
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Waits for the plan answering `(epoch, sequence)`; other plans (answers to earlier states or
/// to refused obstacle sets) are skipped.
fn answer(client: &mut Client, epoch: u64, sequence: u64, within: Duration) -> Option<(PlanStatusCode, u32, String)> {
    let deadline = Instant::now() + within;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return None;
        }
        let plan = client.next_plan(left).expect("receiving plans")?;
        if plan.state_epoch == epoch && plan.state_sequence == sequence {
            return Some((plan.status_code().expect("a known status code"), plan.horizon, plan.reason()));
        }
    }
}

/// A state the daemon can plan from, stamped now.
fn valid_state(rng: &mut Rng, sequence: u64) -> StateSample {
    StateSample {
        epoch: 1,
        sequence,
        stamp_ns: cldnav_client::schema::now_ns(),
        pose: [rng.uniform(0.5, 21.5), rng.uniform(0.5, 9.5), rng.uniform(-3.2, 3.2)],
        control: [rng.uniform(-0.5, 1.0), rng.uniform(-0.5, 0.5)],
    }
}

/// A random polygon of 3 to 16 vertices.
fn random_polygon(rng: &mut Rng) -> Vec<[f64; 2]> {
    let scale = [SMALLEST_OBSTACLE_M, 0.05, 0.5, 3.0, 1e5][rng.below(5) as usize];
    let (cx, cy) = (rng.uniform(-2.0, 24.0), rng.uniform(-2.0, 12.0));
    let n = 3 + rng.below(14) as usize;
    if rng.below(2) == 0 {
        return (0..n).map(|_| [cx + rng.uniform(-scale, scale), cy + rng.uniform(-scale, scale)]).collect();
    }
    let (a, b, turn) = (scale * rng.uniform(0.2, 1.0), scale * rng.uniform(0.2, 1.0), rng.uniform(0.0, 6.3));
    let mut angles: Vec<f64> = (0..n).map(|_| rng.uniform(0.0, std::f64::consts::TAU)).collect();
    angles.sort_by(f64::total_cmp);
    let (s, c) = f64::sin_cos(turn);
    angles
        .iter()
        .map(|t| {
            let (x, y) = (a * t.cos(), b * t.sin());
            [cx + c * x - s * y, cy + s * x + c * y]
        })
        .collect()
}

/// A random request: random bytes over the whole struct, with a known kind most of the time
/// (so each handler is reached).
fn hostile_request(rng: &mut Rng) -> ControlRequest {
    let mut r = control_request(cldnav_client::schema::ControlKind::SetWeights);
    // SAFETY: ControlRequest holds only integers and floats: every bit pattern is valid.
    unsafe { rng.scramble(&mut r) };
    if rng.below(4) != 0 {
        r.kind = 1 + rng.below(4) as u8;
    }
    if r.kind == 2 && rng.below(2) == 0 {
        r.scheme = rng.below(5) as u8;
    }
    r
}

#[test]
fn the_daemon_answers_every_hostile_sample_and_still_plans() {
    let seed = env_u64("CLDNAV_HOSTILE_SEED", 0x5eed_0013);
    let rounds = env_u64("CLDNAV_HOSTILE_ROUNDS", 1000);
    let mut rng = Rng::new(seed);
    let prefix = unique_prefix("hostile");
    let mut daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    // Up and planning.
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let seq = client.publish_state(START, [0.0, 0.0]).unwrap();
        let epoch = client.epoch();
        if answer(&mut client, epoch, seq, Duration::from_millis(500)).is_some() {
            break;
        }
        assert!(Instant::now() < deadline, "the daemon did not start");
    }
    let started = Instant::now();
    let mut sequence = 0;
    let (mut states, mut refused, mut planned, mut requests) = (0, 0, 0, 0);
    for round in 0..rounds {
        let context = format!("seed {seed:#x}, round {round}");
        match rng.below(8) {
            // Random bytes over a whole state sample.
            0 | 1 => {
                let mut s = StateSample::default();
                // SAFETY: StateSample holds only integers and floats.
                unsafe { rng.scramble(&mut s) };
                client.publish_state_raw(s).unwrap();
                let (code, _, _) = answer(&mut client, s.epoch, s.sequence, Duration::from_secs(10))
                    .unwrap_or_else(|| panic!("{context}: no answer to a random state {s:?}"));
                states += 1;
                refused += usize::from(matches!(code, PlanStatusCode::BadInput | PlanStatusCode::StaleInput));
            }
            // A valid state: planned, unless the newest obstacle set stands refused.
            2 | 3 => {
                sequence += 1;
                let s = valid_state(&mut rng, sequence);
                client.publish_state_raw(s).unwrap();
                let (code, horizon, reason) = answer(&mut client, s.epoch, s.sequence, Duration::from_secs(10))
                    .unwrap_or_else(|| panic!("{context}: no answer to the valid state {s:?}"));
                states += 1;
                if matches!(code, PlanStatusCode::BadInput | PlanStatusCode::StaleInput) {
                    assert!(reason.contains("obstacle sample"), "{context}: a valid state refused: {reason}");
                    refused += 1;
                } else {
                    assert!(horizon > 0, "{context}: {code:?} without a plan");
                    planned += 1;
                }
            }
            // Random bytes over a whole obstacle sample.
            4 => client.publish_obstacles_bytes(|o| unsafe { rng.scramble(o) }).unwrap(),
            // Random polygons within the capacities, stamped now: points in a box (mostly not
            // convex) or on an ellipse in angle order (convex), tiny to huge, anywhere on the
            // site, touching the robot's start or not.
            5 => {
                let polygons: Vec<Vec<[f64; 2]>> = (0..rng.below(6)).map(|_| random_polygon(&mut rng)).collect();
                client.publish_obstacles(&polygons, &[]).unwrap();
            }
            // The scene's obstacles again (planning resumes).
            6 => {
                client.publish_obstacles(&factory_obstacles(), &[]).unwrap();
            }
            // A hostile control request: answered, accepted or not.
            _ => {
                let r = hostile_request(&mut rng);
                let response = client
                    .control(&r, Duration::from_secs(10))
                    .unwrap_or_else(|e| panic!("{context}: control request kind {} not answered: {e}", r.kind));
                assert!(!response.message().is_empty(), "{context}: a response says what it did");
                requests += 1;
            }
        }
        assert!(matches!(daemon.child.try_wait(), Ok(None)), "{context}: the daemon exited");
    }
    let elapsed = started.elapsed();
    eprintln!(
        "{rounds} rounds in {elapsed:.1?}: {states} states ({refused} refused, {planned} planned), {requests} control requests"
    );
    // Afterwards: a usable scene, the default scheme and weights, a valid state is planned.
    client.publish_obstacles(&factory_obstacles(), &[]).unwrap();
    client
        .control(&cldnav_client::set_scheme_request(cldnav_client::schema::SchemeCode::Cld), Duration::from_secs(5))
        .unwrap();
    let mut w = control_request(cldnav_client::schema::ControlKind::SetWeights);
    w.weights = cldnav_client::schema::WeightsWire {
        tracking: 1.0,
        heading: 0.05,
        speed: 1.0,
        smoothness: 0.1,
        rate: 0.2,
        learning: 1.0,
        safety: 1.0,
    };
    assert_eq!(client.control(&w, Duration::from_secs(5)).unwrap().accepted, 1);
    let seq = client.publish_state(START, [0.0, 0.0]).unwrap();
    let epoch = client.epoch();
    let (code, horizon, reason) =
        answer(&mut client, epoch, seq, Duration::from_secs(10)).expect("a plan after the hostile run");
    assert!(matches!(code, PlanStatusCode::Ok | PlanStatusCode::Degraded), "{code:?}: {reason}");
    assert_eq!(horizon, 20);
    assert!(planned > 0 && refused > 0 && requests > 0, "every kind of input was exercised");
    assert!(daemon.stop(), "a clean shutdown after the hostile run");
}

/// The two inputs of issue 13 that killed the daemon through the planner (findings 1 and 2):
/// an obstacle whose
/// edge touches the robot, and PMM+Commu with an obstacle of circumradius 0.4 mm. Each must be
/// answered (not `Ok` for the touching one) and the daemon must keep serving.
#[test]
fn the_planner_inputs_that_killed_the_daemon_are_answered() {
    let prefix = unique_prefix("hostile-planner");
    let mut daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    let epoch = client.epoch();
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let seq = client.publish_state(START, [0.0, 0.0]).unwrap();
        if answer(&mut client, epoch, seq, Duration::from_millis(500)).is_some() {
            break;
        }
        assert!(Instant::now() < deadline, "the daemon did not start");
    }
    // Finding 1: a 1 m box whose edge lies on the robot's front edge (the factory footprint,
    // 0.6 m x 0.4 m about the centre; vertices transformed as the planner transforms them), or
    // 1e-12 m ahead of it, at random poses and headings.
    let mut rng = Rng::new(0x70c4);
    for round in 0..40 {
        let pose = [rng.uniform(2.0, 20.0), rng.uniform(1.0, 9.0), rng.uniform(-3.2, 3.2)];
        let gap = if round % 2 == 0 { 0.0 } else { 1e-12 };
        let (sin, cos) = pose[2].sin_cos();
        let world = |x: f64, y: f64| [pose[0] + (cos * x - sin * y), pose[1] + (sin * x + cos * y)];
        let front = 0.3 + gap;
        let touching = vec![world(front, -0.2), world(front + 1.0, -0.2), world(front + 1.0, 0.2), world(front, 0.2)];
        client.publish_obstacles(&[touching], &[]).unwrap();
        let seq = client.publish_state(pose, [0.0, 0.0]).unwrap();
        let (code, _, reason) = answer(&mut client, epoch, seq, Duration::from_secs(10))
            .unwrap_or_else(|| panic!("no answer to the touching pose {pose:?} (round {round}): the daemon died?"));
        assert_ne!(code, PlanStatusCode::Ok, "touching is distance 0, round {round}: {reason}");
        assert!(matches!(daemon.child.try_wait(), Ok(None)), "the daemon exited (finding 1, round {round})");
    }

    // Finding 2: PMM+Commu and a triangle of circumradius 0.4 mm ahead of the robot.
    client.publish_obstacles(&factory_obstacles(), &[]).unwrap();
    let response = client
        .control(
            &cldnav_client::set_scheme_request(cldnav_client::schema::SchemeCode::PmmCommu),
            Duration::from_secs(5),
        )
        .unwrap();
    assert_eq!(response.accepted, 1, "{}", response.message());
    let r = 4e-4;
    let tiny: Vec<[f64; 2]> = (0..3)
        .map(|k| {
            let t = k as f64 * std::f64::consts::TAU / 3.0;
            [2.0 + r * t.cos(), 5.0 + r * t.sin()]
        })
        .collect();
    let mut obstacles = factory_obstacles();
    obstacles.push(tiny);
    client.publish_obstacles(&obstacles, &[]).unwrap();
    let seq = client.publish_state(START, [0.0, 0.0]).unwrap();
    let (code, _, reason) = answer(&mut client, epoch, seq, Duration::from_secs(10)).expect("an answer (finding 2)");
    eprintln!("finding 2 answer: {code:?} {reason}");
    assert!(matches!(daemon.child.try_wait(), Ok(None)), "the daemon exited (finding 2)");
    assert!(daemon.stop());
}
