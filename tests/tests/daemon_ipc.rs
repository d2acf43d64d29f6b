//! The daemon as a separate process, robots as clients over iceoryx2 shared memory.

use std::process::Command;
use std::time::{Duration, Instant};

use cldnav_client::schema::{ControlKind, PlanStatusCode, ProgressCode};
use cldnav_client::{control_request, Client, PlanView};
use cldnav_tests::{example_bin, unique_prefix, Daemon};

const START: [f64; 3] = [1.0, 5.0, 0.0];

/// Publishes `pose` until a plan answering one of the published states arrives (the daemon may
/// still be starting); returns the answered sequence number and the plan.
fn plan_for(client: &mut Client, pose: [f64; 3], within: Duration) -> (u64, PlanView) {
    let deadline = Instant::now() + within;
    while Instant::now() < deadline {
        let seq = client.publish_state(pose, [0.0, 0.0]).unwrap();
        let wait_until = Instant::now() + Duration::from_millis(500);
        while let Some(plan) = client.next_plan(wait_until.saturating_duration_since(Instant::now())).unwrap() {
            if plan.state_epoch == client.epoch() && plan.state_sequence == seq {
                return (seq, plan);
            }
        }
    }
    panic!("no plan within {within:?}");
}

#[test]
fn a_plan_answers_the_published_state() {
    let prefix = unique_prefix("answer");
    let mut daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    let (seq, plan) = plan_for(&mut client, START, Duration::from_secs(20));
    assert_eq!(plan.state_sequence, seq);
    assert!(
        matches!(plan.status_code(), Some(PlanStatusCode::Ok | PlanStatusCode::Degraded)),
        "{:?}",
        plan.status_code()
    );
    assert_eq!(plan.horizon, 20);
    assert_eq!(plan.states()[0], START);
    assert!(plan.clearance().iter().all(|c| *c >= 0.1));
    assert!(plan.solve_us > 0 && plan.mm_iterations >= 1);
    drop(plan);
    assert!(daemon.stop(), "the daemon shuts down cleanly on SIGINT");
}

#[test]
fn a_robot_that_stands_still_gets_stalled_plans_after_the_window() {
    let prefix = unique_prefix("stalled");
    let _daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    let (_, first) = plan_for(&mut client, START, Duration::from_secs(20));
    assert_eq!(first.progress_code(), Some(ProgressCode::Unknown), "the window is not covered yet");
    drop(first);
    // The robot ignores its plans and stands at the start, 5 states a second (factory's window:
    // 3 s; the crate is 2.1 m ahead, farther than d_max).
    let started = Instant::now();
    let mut stalled = None;
    while started.elapsed() < Duration::from_secs(8) && stalled.is_none() {
        std::thread::sleep(Duration::from_millis(200));
        let (_, plan) = plan_for(&mut client, START, Duration::from_secs(5));
        if plan.status_code() == Some(PlanStatusCode::Stalled) {
            stalled = Some((started.elapsed(), plan.progress_code(), plan.reason(), plan.horizon));
        }
    }
    let (after, progress, reason, horizon) = stalled.expect("a Stalled plan within 8 s");
    assert!(after >= Duration::from_millis(2800), "stalled after {after:?}, before the 3 s window");
    assert_eq!(progress, Some(ProgressCode::Stalled));
    assert!(reason.contains("no descent"), "{reason}");
    assert_eq!(horizon, 20, "the plan it still recommends is attached");
}

#[test]
fn control_requests_change_the_plan_or_are_refused_with_a_reason() {
    let prefix = unique_prefix("control");
    let _daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    let (_, before) = plan_for(&mut client, START, Duration::from_secs(20));
    let (version, total_before) = (before.config_version, before.objective.total);
    drop(before);

    let mut r = control_request(ControlKind::SetWeights);
    r.weights.tracking = 5.0;
    r.weights.heading = 0.05;
    r.weights.speed = 1.0;
    r.weights.smoothness = 0.1;
    r.weights.rate = 0.0;
    r.weights.learning = 0.0;
    r.weights.safety = 1.0;
    let response = client.control(&r, Duration::from_secs(5)).unwrap();
    assert_eq!(response.accepted, 1, "{}", response.message());
    assert_eq!(response.config_version, version + 1);
    let (_, after) = plan_for(&mut client, START, Duration::from_secs(10));
    assert_eq!(after.config_version, version + 1, "the next plan is planned with the new weights");
    assert!((after.objective.total - total_before).abs() > 1e-6, "{} vs {total_before}", after.objective.total);
    drop(after);

    let mut bad = control_request(ControlKind::SetWeights);
    bad.weights.rate = f64::NAN;
    let refused = client.control(&bad, Duration::from_secs(5)).unwrap();
    assert_eq!(refused.accepted, 0);
    assert!(refused.message().contains("weight"), "{}", refused.message());
    assert_eq!(refused.config_version, version + 1, "a refused request changes nothing");

    let mut scheme = control_request(ControlKind::SetScheme);
    scheme.scheme = 9;
    let refused = client.control(&scheme, Duration::from_secs(5)).unwrap();
    assert_eq!(refused.accepted, 0);
    assert!(refused.message().contains("unknown scheme"), "{}", refused.message());
    let mut unknown = control_request(ControlKind::SetWeights);
    unknown.kind = 77;
    assert!(client.control(&unknown, Duration::from_secs(5)).unwrap().message().contains("unknown request kind"));
}

fn next_answer(client: &mut Client, within: Duration) -> PlanView {
    client.next_plan(within).unwrap().expect("an answer")
}

/// A way to spoil an obstacle sample.
type Corrupt = dyn Fn(&mut cldnav_client::schema::ObstacleSample);

#[test]
fn bad_samples_get_bad_input_and_the_daemon_keeps_serving() {
    let prefix = unique_prefix("bad");
    let _daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    plan_for(&mut client, START, Duration::from_secs(20));

    let seq = client.publish_state([f64::NAN, 5.0, 0.0], [0.0, 0.0]).unwrap();
    let plan = next_answer(&mut client, Duration::from_secs(5));
    assert_eq!(plan.state_sequence, seq);
    assert_eq!(plan.status_code(), Some(PlanStatusCode::BadInput));
    assert!(plan.reason().contains("not a finite number"), "{}", plan.reason());
    drop(plan);

    let cases: Vec<(&str, Box<Corrupt>)> = vec![
        (
            "over the capacity of 16",
            Box::new(|o| {
                o.count = 1;
                o.polygons[0].vertex_count = 40;
            }),
        ),
        (
            "not convex",
            Box::new(|o| {
                o.count = 1;
                o.polygons[0].vertex_count = 5;
                o.polygons[0].vertices[..5].copy_from_slice(&[[0., 0.], [2., 0.], [1., 0.5], [2., 2.], [0., 2.]]);
            }),
        ),
        ("exceed the capacity of 64", Box::new(|o| o.count = 65)),
    ];
    for (needle, write) in cases {
        client.publish_obstacles_raw(|o| write(o)).unwrap();
        let plan = next_answer(&mut client, Duration::from_secs(5));
        assert_eq!(plan.status_code(), Some(PlanStatusCode::BadInput));
        assert!(plan.reason().contains(needle), "expected `{needle}` in: {}", plan.reason());
    }
    // The daemon serves the next good sample once perception publishes a usable set again.
    client.publish_obstacles(&[vec![[3.4, 4.7], [4.6, 4.7], [4.6, 5.7], [3.4, 5.7]]], &[]).unwrap();
    let (_, plan) = plan_for(&mut client, START, Duration::from_secs(10));
    assert!(matches!(plan.status_code(), Some(PlanStatusCode::Ok | PlanStatusCode::Degraded)));
}

/// Publishes a state and returns the plan that answers it (other plans are skipped).
fn answer_to(client: &mut Client, pose: [f64; 3]) -> PlanView {
    let seq = client.publish_state(pose, [0.0, 0.0]).unwrap();
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let plan = client.next_plan(left).unwrap().unwrap_or_else(|| panic!("no answer to state {seq}"));
        if plan.state_epoch == client.epoch() && plan.state_sequence == seq {
            return plan;
        }
    }
}

#[test]
fn a_refused_obstacle_set_answers_the_robots_next_states_until_a_usable_set_arrives() {
    // Issue 13, finding 7: the refusal answered only the daemon's previous state, and the next
    // state was planned `Ok` against the old obstacles.
    let prefix = unique_prefix("obst-refused");
    let _daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    plan_for(&mut client, START, Duration::from_secs(20));
    let crate_box = vec![[3.4, 4.7], [4.6, 4.7], [4.6, 5.7], [3.4, 5.7]];

    // Non-convex: every state is answered with the refusal, not planned.
    client
        .publish_obstacles_raw(|o| {
            o.count = 1;
            o.polygons[0].vertex_count = 5;
            o.polygons[0].vertices[..5].copy_from_slice(&[[0., 0.], [2., 0.], [1., 0.5], [2., 2.], [0., 2.]]);
        })
        .unwrap();
    for _ in 0..3 {
        let plan = answer_to(&mut client, START);
        assert_eq!(plan.status_code(), Some(PlanStatusCode::BadInput));
        assert!(plan.reason().contains("obstacle sample") && plan.reason().contains("not convex"), "{}", plan.reason());
        assert_eq!(plan.horizon, 0, "no plan to follow");
    }
    client.publish_obstacles(std::slice::from_ref(&crate_box), &[]).unwrap();
    let plan = answer_to(&mut client, START);
    assert!(matches!(plan.status_code(), Some(PlanStatusCode::Ok | PlanStatusCode::Degraded)), "{}", plan.reason());
    drop(plan);

    // Stamped an hour ago: stale, like a state.
    let hour = 3_600_000_000_000;
    let now = cldnav_client::schema::now_ns();
    client.publish_obstacles_at(std::slice::from_ref(&crate_box), &[], now - hour).unwrap();
    let plan = answer_to(&mut client, START);
    assert_eq!(plan.status_code(), Some(PlanStatusCode::StaleInput));
    assert!(plan.reason().contains("obstacle sample") && plan.reason().ends_with(" s old"), "{}", plan.reason());
    drop(plan);
    // Stamped two hours ahead: bad input.
    client.publish_obstacles_at(std::slice::from_ref(&crate_box), &[], now + 2 * hour).unwrap();
    let plan = answer_to(&mut client, START);
    assert_eq!(plan.status_code(), Some(PlanStatusCode::BadInput));
    assert!(plan.reason().ends_with(" s in the future"), "{}", plan.reason());
    drop(plan);
    client.publish_obstacles(&[crate_box], &[]).unwrap();
    let plan = answer_to(&mut client, START);
    assert!(matches!(plan.status_code(), Some(PlanStatusCode::Ok | PlanStatusCode::Degraded)), "{}", plan.reason());
}

#[test]
fn a_second_robot_fails_at_connect_and_disturbs_nothing() {
    let prefix = unique_prefix("second-robot");
    let _daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    plan_for(&mut client, START, Duration::from_secs(20));
    // In this process and in another one (the example robot loop): refused at connect, loudly.
    assert!(matches!(Client::connect(&prefix), Err(cldnav_client::ConnectError::RobotConnected { .. })));
    let other =
        std::process::Command::new(example_bin("robot_loop")).args([prefix.as_str(), "100000"]).output().unwrap();
    assert!(!other.status.success(), "the second robot must not drive");
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert!(stderr.contains("RobotConnected"), "{stderr}");
    for _ in 0..5 {
        let (seq, plan) = plan_for(&mut client, START, Duration::from_secs(10));
        assert_eq!(plan.state_sequence, seq);
    }
}

#[test]
fn a_killed_robot_leaves_the_prefix_to_the_next_one() {
    let prefix = unique_prefix("killclient");
    let _daemon = Daemon::start(&prefix);
    let mut other = std::process::Command::new(example_bin("robot_loop"))
        .args([prefix.as_str(), "100000"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    other.kill().unwrap();
    other.wait().unwrap();
    let mut client = Client::connect(&prefix).expect("a killed robot's ports are cleaned at connect");
    for _ in 0..5 {
        let (seq, plan) = plan_for(&mut client, START, Duration::from_secs(10));
        assert_eq!(plan.state_sequence, seq);
    }
}

/// Issue 23, finding 2: a second process that copies the robot's epoch and next sequence
/// numbers had 141 of 369 of the robot's plans computed from its fake pose. Its states are now
/// refused: every plan the robot reads answers the robot's own pose.
#[test]
fn a_second_state_publisher_cannot_change_a_plan_of_the_robot() {
    use cldnav_client::schema::{services, StateSample};
    use iceoryx2::prelude::*;
    let prefix = unique_prefix("impostor");
    let _daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    plan_for(&mut client, START, Duration::from_secs(20));
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let impostor = services::state(&node, &prefix).unwrap().publisher_builder().create().unwrap();
    let wake = services::event(&node, &prefix, services::Service::Wake).unwrap().notifier_builder().create().unwrap();
    let fake = [15.0, 8.0, 1.0];
    let epoch = client.epoch();
    for _ in 0..60 {
        let seq = client.publish_state(START, [0.0, 0.0]).unwrap();
        // The impostor copies the robot's epoch and sequence number, at another pose.
        let s = StateSample {
            epoch,
            sequence: seq,
            pose: fake,
            stamp_ns: cldnav_client::schema::now_ns(),
            ..client_state()
        };
        impostor.send_copy(s).unwrap();
        let _ = wake.notify_with_custom_event_id(EventId::new(services::WAKE_STATE));
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            let plan = client.next_plan(Duration::from_secs(1)).unwrap();
            if let Some(plan) = plan.filter(|p| p.state_epoch == epoch && p.state_sequence == seq) {
                let first = plan.states()[0];
                assert!(
                    (first[0] - START[0]).abs() < 1e-9 && (first[1] - START[1]).abs() < 1e-9,
                    "planned from {first:?}"
                );
                break;
            }
            assert!(Instant::now() < deadline, "no plan for state {seq}");
        }
    }
}

/// A state sample with every field but the ones the test sets at its default.
fn client_state() -> cldnav_client::schema::StateSample {
    cldnav_client::schema::StateSample::default()
}

#[test]
fn a_daemon_killed_with_sigkill_restarts_at_once_on_the_same_prefix() {
    let prefix = unique_prefix("restart");
    let mut first = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    plan_for(&mut client, START, Duration::from_secs(20));
    first.kill_hard();
    let _second = Daemon::start(&prefix);
    // The same robot drives on with the restarted daemon.
    let (seq, plan) = plan_for(&mut client, START, Duration::from_secs(20));
    assert_eq!(plan.state_sequence, seq);
}

#[test]
fn daemons_on_different_prefixes_do_not_see_each_other() {
    let (pa, pb) = (unique_prefix("iso-a"), unique_prefix("iso-b"));
    let _a = Daemon::start(&pa);
    let _b = Daemon::start(&pb);
    let mut ca = Client::connect(&pa).unwrap();
    let mut cb = Client::connect(&pb).unwrap();
    plan_for(&mut ca, START, Duration::from_secs(20));
    plan_for(&mut cb, [1.0, 4.0, 0.0], Duration::from_secs(20));
    // Traffic on A only: B's client sees nothing new, A's plans answer A's states.
    for _ in 0..3 {
        let (seq, plan) = plan_for(&mut ca, START, Duration::from_secs(10));
        assert_eq!((plan.state_epoch, plan.state_sequence), (ca.epoch(), seq));
    }
    assert!(cb.next_plan(Duration::from_millis(300)).unwrap().is_none(), "B saw A's traffic");
}

#[test]
fn the_daemons_trace_holds_one_record_per_published_plan() {
    let prefix = unique_prefix("trace");
    let path = std::env::temp_dir().join(format!("{prefix}.mcap"));
    let mut daemon = Daemon::start_with(&prefix, &["--trace", path.to_str().unwrap()]);
    let mut client = Client::connect(&prefix).unwrap();
    let mut pose = START;
    let mut last_plan_sequence = 0;
    for _ in 0..6 {
        let (_, plan) = plan_for(&mut client, pose, Duration::from_secs(20));
        last_plan_sequence = plan.sequence;
        pose = plan.states()[1];
    }
    client.publish_state([f64::NAN, 0.0, 0.0], [0.0, 0.0]).unwrap();
    let bad = client.next_plan(Duration::from_secs(5)).unwrap().expect("a BadInput answer");
    assert_eq!(bad.status_code(), Some(PlanStatusCode::BadInput));
    last_plan_sequence = last_plan_sequence.max(bad.sequence);
    drop(bad);
    assert!(daemon.stop(), "clean shutdown writes the trace's summary");
    let out = std::process::Command::new(cldnav_tests::cldnav_bin())
        .args(["trace", "summary", "--json", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["solves"].as_u64().unwrap(), last_plan_sequence, "one record per published plan");
    assert_eq!(v["statuses"]["bad_input"].as_u64(), Some(1));
    assert_eq!(v["dropped"].as_u64(), Some(0));
    assert_eq!(v["cut_short"].as_bool(), Some(false));
    let replay = std::process::Command::new(cldnav_tests::cldnav_bin())
        .args(["trace", "replay", "--json", path.to_str().unwrap()])
        .output()
        .unwrap();
    let r: serde_json::Value = serde_json::from_slice(&replay.stdout).unwrap();
    assert!(r["max_abs_diff"].as_f64().unwrap() <= 1e-9, "the daemon's solves replay exactly: {}", r["max_abs_diff"]);
    assert_eq!(r["exact"], r["replayed"], "every plan bit for bit");
    std::fs::remove_file(&path).unwrap();
}

/// A daemon tracing into a directory rotates its files at the size limit; killed with SIGKILL,
/// it loses at most the open chunk of its newest file: every earlier file is complete, and
/// `trace summary` and `trace replay` read the directory as one run, every plan bit for bit.
#[test]
fn a_rotated_trace_directory_survives_sigkill_and_replays_exactly() {
    let prefix = unique_prefix("trace-dir");
    let dir = std::env::temp_dir().join(&prefix);
    let mut daemon = Daemon::start_with(
        &prefix,
        &["--trace-dir", dir.to_str().unwrap(), "--trace-rotate", "64KiB", "--trace-plan-every", "10"],
    );
    let mut client = Client::connect(&prefix).unwrap();
    let mut pose = START;
    let deadline = Instant::now() + Duration::from_secs(120);
    let files = |dir: &std::path::Path| {
        std::fs::read_dir(dir).map_or(0, |d| {
            d.filter(|e| e.as_ref().is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".mcap"))).count()
        })
    };
    // Drive until the fourth file is begun (each holds a hundred-odd solves).
    while files(&dir) < 4 {
        assert!(Instant::now() < deadline, "no fourth file after 120 s");
        let (_, plan) = plan_for(&mut client, pose, Duration::from_secs(20));
        pose = plan.states()[1];
    }
    std::thread::sleep(Duration::from_millis(300));
    daemon.kill_hard();
    let summary = Command::new(cldnav_tests::cldnav_bin())
        .args(["trace", "summary", "--json", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(summary.status.success(), "{}", String::from_utf8_lossy(&summary.stderr));
    let s: serde_json::Value = serde_json::from_slice(&summary.stdout).unwrap();
    assert!(s["files"].as_u64().unwrap() >= 4, "{s}");
    assert_eq!(s["damaged"], false, "cut short is not damage: {s}");
    let reason = s["cut_reason"].as_str().unwrap_or_default();
    let mut names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    assert!(reason.starts_with(names.last().unwrap()), "only the newest file is cut short: {reason}");
    assert!(s["plans_kept"].as_u64().unwrap() < s["solves"].as_u64().unwrap());
    let replay = Command::new(cldnav_tests::cldnav_bin())
        .args(["trace", "replay", "--json", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(replay.status.success(), "{}", String::from_utf8_lossy(&replay.stderr));
    let r: serde_json::Value = serde_json::from_slice(&replay.stdout).unwrap();
    assert_eq!(r["replayed"], s["solves"], "every record read is replayed");
    assert_eq!(r["exact"], r["replayed"], "every plan bit for bit: {}", r["records"]);
    assert!(r["regenerated"].as_u64().unwrap() > r["compared"].as_u64().unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two daemons on one trace directory: the second is refused at start (the first one's
/// retention would remove its files, and its own the first one's), and the first writes on.
#[test]
fn a_second_daemon_on_a_trace_directory_is_refused() {
    let (pa, pb) = (unique_prefix("dir-a"), unique_prefix("dir-b"));
    let dir = std::env::temp_dir().join(&pa);
    let mut first = Daemon::start_with(&pa, &["--trace-dir", dir.to_str().unwrap()]);
    let mut client = Client::connect(&pa).unwrap();
    plan_for(&mut client, START, Duration::from_secs(20));
    let second = Command::new(cldnav_tests::cldnav_bin())
        .args(["daemon", "--scenario", "factory", "--prefix", &pb, "--trace-dir", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(!second.status.success() && err.contains("another cldnav writes into"), "{err}");
    plan_for(&mut client, START, Duration::from_secs(20));
    assert!(first.stop());
    let files: Vec<_> = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok()).collect();
    assert_eq!(files.iter().filter(|e| e.file_name().to_string_lossy().ends_with(".mcap")).count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_polling_client_gets_its_plan_whether_the_spin_covers_the_solve_or_not() {
    let prefix = unique_prefix("spin");
    let mut daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    plan_for(&mut client, START, Duration::from_secs(20));
    // Spin for the whole wait (no system call), then spin for 1 us and block for the rest.
    for spin in [Duration::from_secs(2), Duration::from_micros(1)] {
        let seq = client.publish_state(START, [0.0, 0.0]).unwrap();
        let plan = client.next_plan_spin(Duration::from_secs(2), spin).unwrap().expect("a plan within 2 s");
        assert_eq!((plan.state_epoch, plan.state_sequence), (client.epoch(), seq), "spin {spin:?}");
    }
    // Nothing published: the wait ends empty at its timeout.
    let started = Instant::now();
    assert!(client.next_plan_spin(Duration::from_millis(100), Duration::from_millis(50)).unwrap().is_none());
    assert!(started.elapsed() >= Duration::from_millis(100));
    assert!(daemon.stop(), "the daemon shuts down cleanly on SIGINT");
}

#[test]
fn the_daemon_shuts_down_on_sigint_while_a_client_floods_it() {
    let prefix = unique_prefix("flood");
    let mut daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    plan_for(&mut client, START, Duration::from_secs(20));
    drop(client);
    // States faster than the daemon can plan: it is served from its spin every round and never
    // blocks, so only its in-loop termination check can stop it.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flooding = {
        let stop = stop.clone();
        let prefix = prefix.clone();
        std::thread::spawn(move || {
            let mut c = Client::connect(&prefix).unwrap();
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                c.publish_state(START, [0.0, 0.0]).unwrap();
                std::thread::sleep(Duration::from_micros(200));
            }
        })
    };
    std::thread::sleep(Duration::from_millis(300));
    let stopped = daemon.stop();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    flooding.join().unwrap();
    assert!(stopped, "the daemon exits cleanly within 5 s of SIGINT under a flood of states");
}

#[test]
fn a_periodic_client_gets_a_plan_for_every_state_promptly() {
    // After two equal gaps the daemon sleeps until just before the next state is due and polls
    // through it (service/pacing.rs). States on time, late (after the polling window), early
    // (during the sleep) and with no forecast must all be taken at once, not at the 500 ms
    // fallback timeout.
    let prefix = unique_prefix("periodic");
    let mut daemon = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    plan_for(&mut client, START, Duration::from_secs(20));
    let started = Instant::now();
    // Due 500 +- 1 ms after 100..400; 503 is late; due 606 after it, 550 is early (a sleep that
    // ignored it would take it after 50 ms); then no forecast (gaps 103, 47) until 850, and 950
    // is on time again.
    let offsets_ms = [100, 200, 300, 400, 503, 550, 650, 750, 850, 950];
    for at in offsets_ms {
        if let Some(rest) = Duration::from_millis(at).checked_sub(started.elapsed()) {
            std::thread::sleep(rest);
        }
        let stamp = cldnav_client::schema::now_ns();
        let seq = client.publish_state_at(START, [0.0, 0.0], stamp).unwrap();
        let plan = client.next_plan(Duration::from_secs(2)).unwrap().expect("a plan within 2 s");
        assert_eq!((plan.state_epoch, plan.state_sequence), (client.epoch(), seq), "state at {at} ms");
        let taken_ms = plan.received_ns.saturating_sub(stamp) as f64 * 1e-6;
        assert!(taken_ms < 25.0, "state at {at} ms taken by the daemon after {taken_ms:.1} ms");
    }
    assert!(daemon.stop(), "the daemon shuts down cleanly on SIGINT");
}

#[test]
fn a_second_daemon_on_a_prefix_refuses_to_start_and_names_the_running_one() {
    // Issue 13, finding 5: two daemons on one prefix both served, from two planners.
    let prefix = unique_prefix("one-per-prefix");
    let mut first = Daemon::start(&prefix);
    let mut client = Client::connect(&prefix).unwrap();
    let (_, plan) = plan_for(&mut client, START, Duration::from_secs(20));
    let first_epoch = plan.epoch;
    drop(plan);
    let mut second = std::process::Command::new(cldnav_tests::cldnav_bin())
        .args(["daemon", "--scenario", "factory", "--prefix", &prefix, "--log-level", "warn"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    while matches!(second.try_wait(), Ok(None)) {
        if Instant::now() >= deadline {
            let _ = second.kill();
            panic!("the second daemon is still running: it serves the prefix too");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let second = second.wait_with_output().unwrap();
    assert!(!second.status.success(), "the second daemon must not serve");
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(stderr.contains("another cldnav daemon already serves prefix"), "{stderr}");
    assert!(stderr.contains(&format!("process {}", first.child.id())), "names the running one: {stderr}");
    assert!(stderr.contains("--takeover"), "{stderr}");
    // The first one still serves, alone: every plan comes from its instance.
    for _ in 0..5 {
        let (_, plan) = plan_for(&mut client, START, Duration::from_secs(10));
        assert_eq!(plan.epoch, first_epoch);
    }
    assert!(matches!(first.child.try_wait(), Ok(None)), "the first daemon is untouched");

    // --takeover: the first shuts down cleanly (SIGTERM), the second serves alone.
    let _second = Daemon::start_with(&prefix, &["--takeover"]);
    let deadline = Instant::now() + Duration::from_secs(15);
    let status = loop {
        if let Ok(Some(status)) = first.child.try_wait() {
            break status;
        }
        assert!(Instant::now() < deadline, "the first daemon did not stop");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "SIGTERM is a clean shutdown: {status:?}");
    let (_, plan) = plan_for(&mut client, START, Duration::from_secs(20));
    let second_epoch = plan.epoch;
    assert_ne!(second_epoch, first_epoch);
    drop(plan);
    for _ in 0..5 {
        let (_, plan) = plan_for(&mut client, START, Duration::from_secs(10));
        assert_eq!(plan.epoch, second_epoch, "one instance answers");
    }
}

/// Starts the daemon on `prefix` with `NOTIFY_SOCKET` set, as a `Type=notify` unit would.
fn start_notifying(prefix: &str, socket: &std::path::Path) -> std::process::Child {
    std::process::Command::new(cldnav_tests::cldnav_bin())
        .args(["daemon", "--scenario", "factory", "--prefix", prefix, "--log-level", "error"])
        .env("NOTIFY_SOCKET", socket)
        .spawn()
        .unwrap()
}

#[test]
fn a_supervised_daemon_reports_ready_and_plans_again_soon_after_a_crash() {
    // What systemd does with docs/systemd/cldnav.service (Type=notify, Restart=always), done
    // here by hand (no systemd in the test environment): read READY=1 from the notification
    // socket, SIGKILL the daemon, start it again at once, time the first plan of the new one.
    let prefix = unique_prefix("supervised");
    let dir = std::env::temp_dir().join(&prefix);
    std::fs::create_dir_all(&dir).unwrap();
    let socket_path = dir.join("notify.sock");
    let socket = std::os::unix::net::UnixDatagram::bind(&socket_path).unwrap();
    socket.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let mut client = Client::connect(&prefix).unwrap();
    let mut buf = [0u8; 256];
    // Stopped (SIGINT, then SIGKILL) if the test fails half-way.
    let mut daemon = Daemon { child: start_notifying(&prefix, &socket_path), prefix: prefix.clone() };
    let n = socket.recv(&mut buf).expect("READY=1 within 20 s");
    let message = String::from_utf8_lossy(&buf[..n]).to_string();
    assert!(message.starts_with("READY=1\n"), "{message}");
    assert!(message.contains(&format!("MAINPID={}", daemon.child.id())), "{message}");
    let (_, plan) = plan_for(&mut client, START, Duration::from_secs(20));
    let mut epoch = plan.epoch;
    drop(plan);
    let mut recoveries = Vec::new();
    for _ in 0..3 {
        let crashed = Instant::now();
        daemon.kill_hard();
        daemon.child = start_notifying(&prefix, &socket_path);
        let n = socket.recv(&mut buf).expect("READY=1 after the restart");
        assert!(buf[..n].starts_with(b"READY=1"));
        let ready = crashed.elapsed();
        let (_, plan) = plan_for(&mut client, START, Duration::from_secs(20));
        let planned = crashed.elapsed();
        assert_ne!(plan.epoch, epoch, "the plan comes from the restarted daemon");
        epoch = plan.epoch;
        recoveries.push((ready, planned));
    }
    eprintln!("kill -9 to READY=1 / to the first plan: {recoveries:?}");
    for (_, planned) in &recoveries {
        assert!(*planned < Duration::from_secs(5), "{recoveries:?}");
    }
    let _ = Command::new("kill").args(["-INT", &daemon.child.id().to_string()]).status();
    let n = socket.recv(&mut buf).expect("STOPPING=1 at shutdown");
    assert_eq!(&buf[..n], b"STOPPING=1");
    assert!(daemon.child.wait().unwrap().success());
    let _ = std::fs::remove_dir_all(&dir);
}
