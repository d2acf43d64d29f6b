//! The MCAP trace: every field survives a write and a read; replay reproduces the plans exactly
//! and a changed weight changes them; a file cut at any byte is read up to its last complete
//! chunk without a panic; foreign files get clear errors.

use cldnav::planner::{Planner, RobotState, Snapshot, WarmStart};
use cldnav::scenario::Scenario;
use cldnav::trace::reader::read_bytes;
use cldnav::trace::writer::{parse_mode, DEFAULT_MODE};
use cldnav::trace::{read, ConfigRecord, SolveRecord, TraceOptions, TraceReadError, TraceWriter};

/// Drives `steps` closed-loop replans on factory and returns their records.
fn records(steps: usize) -> (Scenario, Vec<SolveRecord>) {
    let sc = Scenario::load("factory").unwrap();
    let m = &sc.mission;
    let mut planner = Planner::new();
    let mut warm = WarmStart::default();
    let ledger = m.empty_ledger();
    let mut state = sc.start_state();
    let mut out = Vec::new();
    for i in 0..steps {
        let before = warm.state();
        let snap = Snapshot::new(state, &sc.obstacles, m, &ledger);
        let outcome = planner.plan(&snap, &mut warm);
        let u = outcome.plan.controls[0];
        out.push(SolveRecord {
            plan_sequence: i as u64 + 1,
            state_sequence: i as u64 + 1,
            stamp_ns: 1_000_000_000 + i as u64 * 200_000_000,
            config_version: 1,
            state: Some(state),
            obstacles: sc.obstacles.clone(),
            motions: Vec::new(),
            obstacles_time_s: None,
            ledger: ledger.clone(),
            warm: before,
            outcome,
        });
        state =
            RobotState { pose: m.robot.kinematics.step(state.pose, u, 0.2), control: u, time_s: (i + 1) as f64 * 0.2 };
    }
    (sc, out)
}

fn write(path: &std::path::Path, sc: &Scenario, recs: &[SolveRecord]) {
    let w = TraceWriter::create(path, 4096).unwrap();
    w.config(ConfigRecord { version: 1, mission: sc.mission.clone() });
    for r in recs {
        assert!(w.solve(r.clone()));
    }
    let stats = w.finish().unwrap();
    assert_eq!(stats.solves_written as usize, recs.len());
    assert_eq!(stats.solves_dropped, 0);
}

/// A file in this test process's temporary directory, removed (and the directory, once empty)
/// when the test that made it ends, passed or failed.
struct TmpFile(std::path::PathBuf);

impl std::ops::Deref for TmpFile {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::path::Path> for TmpFile {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for TmpFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
        if let Some(dir) = self.0.parent() {
            let _ = std::fs::remove_dir(dir); // fails while another test's file is in it
        }
    }
}

fn tmp(name: &str) -> TmpFile {
    let dir = std::env::temp_dir().join(format!("cldnav-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    TmpFile(dir.join(name))
}

#[test]
fn records_read_back_field_for_field_and_replay_exactly() {
    let (sc, recs) = records(8);
    let path = tmp("roundtrip.mcap");
    write(&path, &sc, &recs);
    let t = read(&path).unwrap();
    assert!(!t.cut_short);
    assert_eq!(t.stats.unwrap().solves_written, 8);
    assert_eq!(t.solves.len(), recs.len());
    for (a, b) in recs.iter().zip(&t.solves) {
        // Every field, compared through its full serialized form (floats round-trip exactly).
        assert_eq!(serde_json::to_value(a).unwrap(), serde_json::to_value(b).unwrap());
        assert_eq!(a.outcome, b.outcome);
    }
    assert_eq!(serde_json::to_value(&t.configs[&1]).unwrap(), serde_json::to_value(&sc.mission).unwrap());

    let same = cldnav::trace::replay::replay(&t, |_| {});
    assert_eq!(same.replayed, 8);
    assert!(same.max_abs_diff <= 1e-9, "unchanged replay differs by {}", same.max_abs_diff);
    let changed = cldnav::trace::replay::replay(&t, |m| m.weights.rate = 1.0);
    assert!(changed.max_abs_diff > 1e-3, "a changed weight changes the plans: {}", changed.max_abs_diff);
}

#[test]
fn a_trace_cut_anywhere_reads_up_to_its_last_complete_chunk() {
    let (sc, recs) = records(3);
    // Enough records for several 256 KiB chunks.
    let many: Vec<SolveRecord> = (0..150)
        .map(|i| {
            let mut r = recs[i % 3].clone();
            r.plan_sequence = i as u64 + 1;
            r
        })
        .collect();
    let path = tmp("cut.mcap");
    write(&path, &sc, &many);
    let bytes = std::fs::read(&path).unwrap();
    let full = read_bytes(&bytes, "full").unwrap();
    assert_eq!(full.solves.len(), 150);
    let mut previous = 0;
    let mut saw_partial = false;
    let step = (bytes.len() / 97).max(1);
    for cut in (0..bytes.len()).step_by(step).chain([bytes.len() - 1]) {
        match read_bytes(&bytes[..cut], "cut") {
            Ok(t) => {
                assert!(t.cut_short, "a file cut at {cut} of {} says so", bytes.len());
                assert!(t.solves.len() >= previous, "more bytes never give fewer records");
                previous = t.solves.len();
                saw_partial |= !t.solves.is_empty() && t.solves.len() < 150;
                for (i, r) in t.solves.iter().enumerate() {
                    assert_eq!(r.plan_sequence, i as u64 + 1, "records come back in order, none invented");
                }
            }
            Err(TraceReadError::NotMcap(_)) => assert!(cut < 8, "only a cut inside the magic is not MCAP ({cut})"),
            Err(e) => panic!("cut at {cut}: {e}"),
        }
    }
    assert!(saw_partial, "some cut keeps the completed chunks");
}

#[test]
fn foreign_files_get_clear_errors() {
    let junk = tmp("junk.mcap");
    std::fs::write(&junk, b"definitely not mcap").unwrap();
    assert!(matches!(read(&junk), Err(TraceReadError::NotMcap(_))));
    let foreign = tmp("foreign.mcap");
    {
        let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&foreign).unwrap())).unwrap();
        let s = w.add_schema("x", "jsonschema", b"{}").unwrap();
        let c = w.add_channel(s, "/other", "json", &Default::default()).unwrap();
        let h = mcap::records::MessageHeader { channel_id: c, sequence: 0, log_time: 1, publish_time: 1 };
        w.write_to_known_channel(&h, b"{}").unwrap();
        w.finish().unwrap();
    }
    assert!(matches!(read(&foreign), Err(TraceReadError::NotCldnav(_))));
    assert!(matches!(read(std::path::Path::new("/nonexistent/t.mcap")), Err(TraceReadError::Io { .. })));
}

/// Finding 10 (issue 13): traces were written 0644 (the umask's default), readable by every local
/// user, though one holds the site's map and sensor positions. Now 0600 unless asked otherwise,
/// set exactly (the umask does not add or remove bits; an existing file is changed too).
#[cfg(unix)]
#[test]
fn traces_are_owner_only_unless_a_mode_is_given() {
    use std::os::unix::fs::PermissionsExt;
    let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    let (sc, recs) = records(1);
    let path = tmp("mode-default.mcap");
    std::fs::write(&path, b"old").unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).unwrap();
    write(&path, &sc, &recs);
    assert_eq!(mode(&path), 0o600, "the default, also over an existing 0644 file");
    assert_eq!(DEFAULT_MODE, 0o600);

    let shared = tmp("mode-640.mcap");
    let w = TraceWriter::create_with(&shared, &TraceOptions { mode: 0o640, ..TraceOptions::default() }).unwrap();
    w.config(ConfigRecord { version: 1, mission: sc.mission.clone() });
    w.finish().unwrap();
    assert_eq!(mode(&shared), 0o640);
    assert!(read(&shared).is_ok());

    assert!(
        TraceWriter::create_with(&tmp("mode-bad.mcap"), &TraceOptions { mode: 0o4755, ..Default::default() }).is_err()
    );
    assert_eq!(parse_mode("600"), Ok(0o600));
    assert_eq!(parse_mode("0o640"), Ok(0o640));
    assert_eq!(parse_mode("0644"), Ok(0o644));
    for bad in ["", "8", "1777", "rw-r--r--", "-1"] {
        assert!(parse_mode(bad).is_err(), "{bad:?}");
    }
}

/// A trace is input too: a recorded mission the planner cannot take (here a learning exponent
/// that made the program builder panic, issue 13 finding 3) is refused by replay with the field
/// named, and the other records still replay.
#[test]
fn replay_refuses_a_recorded_mission_the_planner_cannot_take() {
    let (sc, recs) = records(2);
    let path = tmp("bad-mission.mcap");
    let w = TraceWriter::create(&path, 64).unwrap();
    w.config(ConfigRecord { version: 1, mission: sc.mission.clone() });
    let mut bad = sc.mission.clone();
    bad.models[0].b = 5e-324;
    w.config(ConfigRecord { version: 2, mission: bad });
    for (i, r) in recs.iter().enumerate() {
        let mut r = r.clone();
        r.config_version = 1 + i as u64;
        assert!(w.solve(r));
    }
    w.finish().unwrap();
    let t = read(&path).unwrap();
    let report = cldnav::trace::replay::replay(&t, |_| {});
    assert_eq!((report.replayed, report.refused), (1, 1));
    assert!(report.refusals[0].contains("models[0].b"), "{:?}", report.refusals);
}
