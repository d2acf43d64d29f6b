//! Exactly one daemon per prefix, also when several start at the same instant (issue 23,
//! finding 1: before the prefix lock, two simultaneous starts both served in 6 of 10 trials).

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use cldnav_tests::{cldnav_bin, unique_prefix};

/// Daemons started together in each trial.
const AT_ONCE: usize = 3;
/// Trials.
const TRIALS: usize = 100;

/// Children killed when dropped, so that a failed trial leaves no daemon behind.
struct Reaped(Vec<Child>);

impl Drop for Reaped {
    fn drop(&mut self) {
        for child in &mut self.0 {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

fn start(prefix: &str) -> Child {
    Command::new(cldnav_bin())
        .args(["daemon", "--scenario", "factory", "--prefix", prefix, "--log-level", "warn"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cldnav daemon starts")
}

/// Starts [`AT_ONCE`] daemons on one fresh prefix back to back and waits (up to 20 s) until all
/// but one have exited; returns the refusals' stderr and the survivor, or panics naming what
/// happened.
fn trial(trial: usize, prefix: &str) -> (Vec<String>, Reaped) {
    let mut running = Reaped((0..AT_ONCE).map(|_| start(prefix)).collect());
    let mut refused = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(20);
    while running.0.len() > 1 {
        let mut still = Vec::new();
        for mut child in std::mem::take(&mut running.0) {
            match child.try_wait() {
                Ok(Some(_)) => refused.push(child.wait_with_output().expect("output")),
                _ => still.push(child),
            }
        }
        running.0 = still;
        assert!(
            running.0.len() <= 1 || Instant::now() < deadline,
            "trial {trial}: {} daemons still running on one prefix after 20 s",
            running.0.len()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(running.0.len(), 1, "trial {trial}: one daemon serves");
    let texts = refused
        .iter()
        .map(|o| {
            assert!(!o.status.success(), "trial {trial}: a refused daemon exits with an error");
            String::from_utf8_lossy(&o.stderr).into_owned()
        })
        .collect();
    (texts, running)
}

/// Publishes a state on `prefix` until a plan answers it (up to 20 s).
fn answered(prefix: &str, trial: usize) {
    let mut client = cldnav_client::Client::connect(prefix).expect("connect");
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let seq = client.publish_state([1.0, 5.0, 0.0], [0.0, 0.0]).expect("publish");
        if let Some(plan) = client.next_plan(Duration::from_millis(200)).expect("receive") {
            if plan.state_sequence == seq {
                return;
            }
        }
        assert!(Instant::now() < deadline, "trial {trial}: no daemon answers on the prefix");
    }
}

#[test]
fn daemons_started_at_the_same_instant_leave_exactly_one_serving() {
    for t in 0..TRIALS {
        let prefix = unique_prefix(&format!("at-once-{t}"));
        let (refusals, mut reaped) = trial(t, &prefix);
        let survivor = &mut reaped.0[0];
        for text in &refusals {
            assert!(text.contains("another cldnav daemon already serves prefix"), "trial {t}: {text}");
            assert!(text.contains(&format!("process {}", survivor.id())), "trial {t}: names the one serving: {text}");
        }
        // The survivor serves: it answers a state (and only then is SIGTERM a clean stop: a
        // daemon that has not yet installed its signal handling dies by the signal).
        answered(&prefix, t);
        assert!(matches!(survivor.try_wait(), Ok(None)), "trial {t}: the survivor stopped");
        let _ = Command::new("kill").args(["-TERM", &survivor.id().to_string()]).status();
        let status = survivor.wait().expect("reaped");
        assert!(status.success(), "trial {t}: SIGTERM is a clean shutdown: {status:?}");
        // The daemon leaves its lock file (removing it would race a daemon waiting on it).
        let _ = std::fs::remove_file(format!("/tmp/cldnav-{prefix}.lock"));
    }
}
