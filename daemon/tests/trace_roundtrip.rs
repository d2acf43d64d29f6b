//! The MCAP trace: every field survives a write and a read; replay reproduces the plans exactly
//! and a changed weight changes them; a file cut at any byte is read up to its last complete
//! chunk without a panic; foreign files get clear errors.

use cldnav::planner::mission::Mission;
use cldnav::planner::{Planner, RobotState, Snapshot, WarmStart};
use cldnav::scenario::Scenario;
use cldnav::trace::reader::read_bytes;
use cldnav::trace::writer::{parse_mode, DEFAULT_MODE};
use cldnav::trace::{
    read, ConfigRecord, OutcomeBrief, RecordPolicy, Rotation, SolveRecord, TraceOptions, TraceReadError, TraceWriter,
};

/// Drives `steps` closed-loop replans on factory and returns their records.
fn records(steps: usize) -> (Scenario, Vec<SolveRecord>) {
    let mut sc = Scenario::load("factory").unwrap();
    // These tests are about the records, not the machine: with the wall-clock deadline a loaded
    // machine (the test command runs tests in parallel) can cut a replan short and change them.
    sc.mission.settings.deadline = cldnav::planner::settings::Deadline::Off;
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
            warm_controls_from: None,
            brief: cldnav::trace::OutcomeBrief::of(&outcome),
            outcome: Some(outcome),
        });
        state =
            RobotState { pose: m.robot.kinematics.step(state.pose, u, 0.2), control: u, time_s: (i + 1) as f64 * 0.2 };
    }
    (sc, out)
}

fn write(path: &std::path::Path, sc: &Scenario, recs: &[SolveRecord]) {
    write_with(path, sc, recs, &TraceOptions { queue: 4096, ..TraceOptions::default() });
}

fn write_with(path: &std::path::Path, sc: &Scenario, recs: &[SolveRecord], options: &TraceOptions) {
    let w = TraceWriter::create_with(path, &TraceOptions { queue: 4096, ..options.clone() }).unwrap();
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

/// What a written record reads back as: the same record, its warm start's controls named by
/// the plan before it where they are that plan's.
fn as_read_back(recs: &[SolveRecord], i: usize) -> SolveRecord {
    let mut r = recs[i].clone();
    let previous = i.checked_sub(1).and_then(|p| recs[p].outcome.as_ref()).map(|o| &o.plan.controls);
    if previous.is_some_and(|c| !c.is_empty() && *c == r.warm.previous_controls) {
        r.warm.previous_controls.clear();
        r.warm_controls_from = Some(recs[i - 1].plan_sequence);
    }
    r
}

#[test]
fn records_read_back_field_for_field_and_replay_exactly() {
    let (sc, recs) = records(8);
    let path = tmp("roundtrip.mcap");
    let options = TraceOptions { policy: RecordPolicy::EVERYTHING, ..TraceOptions::default() };
    write_with(&path, &sc, &recs, &options);
    let t = read(&path).unwrap();
    assert!(!t.cut_short);
    assert_eq!(t.stats.unwrap().solves_written, 8);
    assert_eq!(t.stats.unwrap().plans_kept, 8);
    assert_eq!(t.solves.len(), recs.len());
    for (i, b) in t.solves.iter().enumerate() {
        // Every field, compared through its full serialized form (floats round-trip exactly).
        let a = as_read_back(&recs, i);
        assert_eq!(serde_json::to_value(&a).unwrap(), serde_json::to_value(b).unwrap());
        assert_eq!(a.outcome, b.outcome);
    }
    assert!(t.solves[1..].iter().all(|r| r.warm_controls_from.is_some()), "the warm start is the plan before");
    assert_eq!(serde_json::to_value(&t.configs[&1]).unwrap(), serde_json::to_value(&sc.mission).unwrap());

    let same = cldnav::trace::replay::replay(&t, None);
    assert_eq!((same.replayed, same.compared, same.exact), (8, 8, 8));
    assert_eq!(same.max_abs_diff, 0.0, "unchanged replay differs by {}", same.max_abs_diff);
    let changed = cldnav::trace::replay::replay(&t, Some(&|m: &mut Mission| m.weights.rate = 1.0));
    assert!(changed.max_abs_diff > 1e-3, "a changed weight changes the plans: {}", changed.max_abs_diff);
}

/// The default policy keeps the full outcome of the first record and of every one not `Ok`;
/// replay regenerates the others bit for bit, says so, and catches a plan that differs.
#[test]
fn omitted_plans_are_regenerated_bit_for_bit() {
    let (sc, recs) = records(40);
    let path = tmp("compact.mcap");
    write(&path, &sc, &recs);
    let t = read(&path).unwrap();
    let kept: Vec<usize> = (0..40).filter(|i| t.solves[*i].outcome.is_some()).collect();
    assert_eq!(kept.len(), 1 + recs[1..].iter().filter(|r| r.brief.status != cldnav::planner::PlanStatus::Ok).count());
    assert!(kept.len() < 40 && kept[0] == 0, "{kept:?}");
    for (i, r) in t.solves.iter().enumerate() {
        assert_eq!(r.brief, recs[i].brief, "every record keeps its brief");
    }
    let report = cldnav::trace::replay::replay(&t, None);
    assert_eq!((report.replayed, report.regenerated, report.exact), (40, 40 - kept.len(), 40));

    // A regenerated plan that differs from the recorded one is caught by its digest.
    let mut tampered = t.clone();
    let victim = (0..40).find(|i| !kept.contains(i)).unwrap();
    tampered.solves[victim].brief.plan_digest = "0123456789abcdef".into();
    let report = cldnav::trace::replay::replay(&tampered, None);
    assert_eq!(report.exact, 39);
    assert!(report.records.iter().any(|d| d.plan_sequence == victim as u64 + 1 && d.regenerated && !d.exact));

    // A warm start that names a plan the replay does not have is refused, not guessed.
    let mut gap = t.clone();
    let later = (victim + 1..40).find(|i| gap.solves[*i].warm_controls_from.is_some()).unwrap();
    gap.solves.remove(later - 1);
    let report = cldnav::trace::replay::replay(&gap, None);
    // (Records after it that lean on it in turn are refused too, up to the next kept plan.)
    assert!(report.refused >= 1 && report.exact + report.refused == 39, "{report:?}");
    assert!(report.refusals[0].contains(&format!("plan {}: its warm start", later + 1)), "{:?}", report.refusals);
}

/// A record written before briefs existed (the whole outcome, no brief) reads with the brief
/// made from its outcome.
#[test]
fn a_record_from_before_briefs_reads_with_its_brief() {
    let (sc, recs) = records(2);
    let old = tmp("old.mcap");
    {
        let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&old).unwrap())).unwrap();
        let s = w.add_schema("x", "jsonschema", b"{}").unwrap();
        let config = w.add_channel(s, "/cldnav/config", "json", &Default::default()).unwrap();
        let solve = w.add_channel(s, "/cldnav/solve", "json", &Default::default()).unwrap();
        let h = |channel_id| mcap::records::MessageHeader { channel_id, sequence: 0, log_time: 1, publish_time: 1 };
        let c = serde_json::to_vec(&ConfigRecord { version: 1, mission: sc.mission.clone() }).unwrap();
        w.write_to_known_channel(&h(config), &c).unwrap();
        for r in &recs {
            let mut v = serde_json::to_value(r).unwrap();
            v.as_object_mut().unwrap().remove("brief");
            w.write_to_known_channel(&h(solve), &serde_json::to_vec(&v).unwrap()).unwrap();
        }
        w.finish().unwrap();
    }
    let t = read(&old).unwrap();
    assert_eq!(t.solves.len(), 2);
    for (a, b) in recs.iter().zip(&t.solves) {
        assert_eq!(b.brief, OutcomeBrief::of(a.outcome.as_ref().unwrap()));
    }
    assert_eq!(cldnav::trace::replay::replay(&t, None).exact, 2);
}

/// A directory rotates at its size limit, every closed file complete and starting with its
/// configuration, the oldest removed beyond the total, and replay over the files left is exact.
#[test]
fn a_trace_directory_rotates_keeps_its_total_and_replays_across_files() {
    let (sc, recs) = records(200);
    let dir = tmp("rotated");
    let rotation = Rotation { max_bytes: Some(64 << 10), max_age: None, keep_bytes: Some(160 << 10) };
    let w = TraceWriter::create_in(&dir, &TraceOptions::default(), &rotation).unwrap();
    w.config(ConfigRecord { version: 1, mission: sc.mission.clone() });
    for r in &recs {
        assert!(w.solve(r.clone()));
    }
    let stats = w.finish().unwrap();
    assert_eq!(stats.solves_written, 200);
    assert!(stats.files >= 3, "{stats:?}");
    assert!(stats.files_removed >= 1, "{stats:?}");
    let files = cldnav::trace::trace_dir::trace_files(&dir).unwrap();
    assert_eq!(files.len() as u64, stats.files - stats.files_removed);
    // Within the total, give or take the chunk a file's size is checked after (256 KiB before
    // compression).
    assert!(files.iter().map(|(_, b)| b).sum::<u64>() <= (160 << 10) + (128 << 10), "{files:?}");
    let mut next = None;
    let mut replayed = 0;
    for (path, bytes) in &files[..files.len() - 1] {
        assert!(*bytes >= 64 << 10 && *bytes < (64 << 10) + (128 << 10), "{path:?}: {bytes} bytes");
    }
    for (path, _) in &files {
        let t = read(path).unwrap();
        assert!(!t.cut_short, "{path:?} is complete");
        assert!(t.configs.contains_key(&1), "{path:?} has its configuration");
        let first = t.solves[0].plan_sequence;
        assert!(next.is_none_or(|n| n == first), "{path:?} continues where the one before ended");
        assert!(t.solves[0].warm_controls_from.is_none(), "a file does not lean on the one before");
        next = Some(t.solves.last().unwrap().plan_sequence + 1);
        let r = cldnav::trace::replay::replay(&t, None);
        assert_eq!((r.exact, r.refused), (t.solves.len(), 0), "{path:?}");
        replayed += r.replayed;
    }
    assert_eq!(next, Some(201), "the newest file ends with the last record");
    assert!(replayed < 200 && replayed > 0);
    let _ = std::fs::remove_dir_all(&dir);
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
    let report = cldnav::trace::replay::replay(&t, None);
    assert_eq!((report.replayed, report.refused), (1, 1));
    assert!(report.refusals[0].contains("models[0].b"), "{:?}", report.refusals);
}
