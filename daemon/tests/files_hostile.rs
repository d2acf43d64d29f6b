//! Files cannot kill the tools (issue 13, findings 3 and 4): property tests over the entry points
//! that read files — the scenario parser and validation (and one replan of whatever it accepts),
//! the MCAP trace reader, the CSV readers of the fits. Each must return a value or a typed error
//! that names what is wrong; never panic, never abort on an allocation.
//!
//! Case counts are set per test so the whole file runs in well under a minute in CI;
//! `CLDNAV_PROPTEST_CASES=N cargo test -p cldnav --test files_hostile` runs N cases of each (the
//! cargo-fuzz targets in `fuzz/` are the long-running version).

use cldnav::fit::learning::fit_learning;
use cldnav::fit::samples::{parse_channel_samples, parse_learning_results, CHANNEL_COLUMNS};
use cldnav::planner::{Planner, RobotState, Snapshot, WarmStart};
use cldnav::scenario::{Scenario, ScenarioError, BUILT_IN};
use cldnav::trace::reader::{read_bytes, DamageKind};
use cldnav::trace::{ConfigRecord, SolveRecord, TraceReadError, TraceWriter};
use proptest::prelude::*;
use proptest::test_runner::Config;

fn config(default_cases: u32) -> Config {
    let cases = std::env::var("CLDNAV_PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default_cases);
    Config { cases, failure_persistence: None, ..Config::default() }
}

/// Numbers the validation must place: zero, the smallest subnormal, huge, negative, not finite.
const HOSTILE_NUMBERS: &[&str] = &[
    "0",
    "-0.0",
    "5e-324",
    "1e-17",
    "1e-300",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "-inf",
    "1e6",
    "-1",
    "3",
    "0.5",
    "1e12",
    "9223372036854775807",
    "-9223372036854775808",
    "1.7976931348623157e308",
];

/// Byte ranges of the numbers in a TOML text (a digit, or a sign followed by one, and what
/// continues a number).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || (b[i] == b'-'
                && b.get(i + 1).is_some_and(u8::is_ascii_digit)
                && (i == 0 || !b[i - 1].is_ascii_alphanumeric()));
        if starts && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b"+-.eE".contains(&b[i])) {
                i += 1;
            }
            spans.push((s, i));
        } else {
            i += 1;
        }
    }
    spans
}

/// One edit of a scenario text.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the `n`-th number with a hostile one.
    Number(usize, usize),
    /// Delete the `n`-th line.
    DeleteLine(usize),
    /// Duplicate the `n`-th line.
    DuplicateLine(usize),
    /// Insert bytes at a position (a fraction of the length).
    Insert(u16, Vec<u8>),
    /// Keep only a prefix (a fraction of the length).
    Truncate(u16),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        6 => (any::<usize>(), 0..HOSTILE_NUMBERS.len()).prop_map(|(n, v)| Edit::Number(n, v)),
        1 => any::<usize>().prop_map(Edit::DeleteLine),
        1 => any::<usize>().prop_map(Edit::DuplicateLine),
        1 => (any::<u16>(), proptest::collection::vec(any::<u8>(), 1..8)).prop_map(|(p, b)| Edit::Insert(p, b)),
        1 => any::<u16>().prop_map(Edit::Truncate),
    ]
}

fn apply(text: &str, e: &Edit) -> String {
    let at = |frac: u16| {
        let mut p = (text.len() as u64 * frac as u64 / u16::MAX as u64) as usize;
        while !text.is_char_boundary(p) {
            p -= 1;
        }
        p
    };
    match e {
        Edit::Number(n, v) => {
            let spans = number_spans(text);
            let Some(&(s, t)) = spans.get(n % spans.len().max(1)) else { return text.to_string() };
            format!("{}{}{}", &text[..s], HOSTILE_NUMBERS[*v], &text[t..])
        }
        Edit::DeleteLine(n) | Edit::DuplicateLine(n) => {
            let mut lines: Vec<&str> = text.lines().collect();
            let i = n % lines.len().max(1);
            if matches!(e, Edit::DeleteLine(_)) {
                lines.remove(i);
            } else {
                let l = lines[i];
                lines.insert(i, l);
            }
            lines.join("\n")
        }
        Edit::Insert(p, bytes) => {
            let p = at(*p);
            format!("{}{}{}", &text[..p], String::from_utf8_lossy(bytes), &text[p..])
        }
        Edit::Truncate(p) => text[..at(*p)].to_string(),
    }
}

/// One replan from the scenario's start: whatever validation accepts, the planner takes.
fn one_replan(sc: &Scenario) {
    let m = &sc.mission;
    let ledger = m.empty_ledger();
    let state = sc.start_state();
    let snap = Snapshot::new(state, &sc.obstacles, m, &ledger);
    let out = Planner::new().plan(&snap, &mut WarmStart::default());
    assert!(out.plan.controls.iter().flatten().all(|u| u.is_finite()), "{:?}", out.status);
}

proptest! {
    #![proptest_config(config(40))]

    /// The built-in scenes with one to three random edits: parsed and validated, or refused with
    /// the field named; what is accepted plans once without a panic.
    #[test]
    fn scenario_files_with_random_edits(scene in 0..BUILT_IN.len(), edits in proptest::collection::vec(edit(), 1..4)) {
        let mut text = BUILT_IN[scene].1.to_string();
        for e in &edits {
            text = apply(&text, e);
        }
        match Scenario::from_toml(&text) {
            Ok(sc) => one_replan(&sc),
            Err(ScenarioError::Invalid { field, message }) => {
                prop_assert!(!field.is_empty() && !message.is_empty());
            }
            Err(ScenarioError::Parse(message)) => prop_assert!(!message.is_empty()),
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}

/// Finding 3's file, and each number of the scene replaced by each hostile value once: the
/// systematic version of the random edits above (about 2,000 files, validation only).
#[test]
fn every_number_of_the_factory_scene_replaced_by_every_hostile_value() {
    let text = BUILT_IN[0].1;
    let spans = number_spans(text);
    assert!(spans.len() > 100, "the scene has its numbers: {}", spans.len());
    let mut accepted = 0;
    for n in 0..spans.len() {
        for v in 0..HOSTILE_NUMBERS.len() {
            match Scenario::from_toml(&apply(text, &Edit::Number(n, v))) {
                Ok(_) => accepted += 1,
                Err(ScenarioError::Invalid { field, .. }) => assert!(!field.is_empty()),
                Err(ScenarioError::Parse(m)) => assert!(!m.is_empty()),
                Err(e) => panic!("{e}"),
            }
        }
    }
    assert!(accepted > 0, "some replacements are valid");
    let b = text.replace("b = 0.3781", "b = 5e-324");
    match Scenario::from_toml(&b) {
        Err(ScenarioError::Invalid { field, .. }) => assert_eq!(field, "models[0].b"),
        other => panic!("b = 5e-324 must be refused by name: {:?}", other.map(|_| ())),
    }
}

/// A real trace (several LZ4 chunks) and its records, made once.
fn trace_bytes() -> &'static (Vec<u8>, usize) {
    static TRACE: std::sync::OnceLock<(Vec<u8>, usize)> = std::sync::OnceLock::new();
    TRACE.get_or_init(|| {
        let sc = Scenario::load("factory").expect("factory");
        let m = &sc.mission;
        let ledger = m.empty_ledger();
        let mut planner = Planner::new();
        let mut warm = WarmStart::default();
        let mut state = sc.start_state();
        let mut base = Vec::new();
        for i in 0..3 {
            let before = warm.state();
            let snap = Snapshot::new(state, &sc.obstacles, m, &ledger);
            let outcome = planner.plan(&snap, &mut warm);
            let u = outcome.plan.controls[0];
            base.push(SolveRecord {
                plan_sequence: 0,
                state_sequence: i + 1,
                stamp_ns: 1_000_000_000 + i * 200_000_000,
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
            state = RobotState { pose: m.robot.kinematics.step(state.pose, u, 0.2), control: u, time_s: 0.2 };
        }
        let n = 120;
        let dir = std::env::temp_dir().join(format!("cldnav-hostile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("base.mcap");
        let w = TraceWriter::create(&path, 4096).expect("writer");
        w.config(ConfigRecord { version: 1, mission: sc.mission.clone() });
        for i in 0..n {
            let mut r = base[i % 3].clone();
            r.plan_sequence = i as u64 + 1;
            assert!(w.solve(r));
        }
        w.finish().expect("finish");
        let bytes = std::fs::read(&path).expect("read back");
        let _ = std::fs::remove_dir_all(&dir);
        (bytes, n)
    })
}

/// Offsets of the top-level records' length fields (opcode at `o`, length at `o + 1`).
fn length_fields(bytes: &[u8]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() {
        out.push(pos + 1);
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap());
        if bytes[pos] == 0x02 || len > (bytes.len() - pos - 9) as u64 {
            break;
        }
        pos += 9 + len as usize;
    }
    out
}

/// A damage to a trace file.
#[derive(Debug, Clone)]
enum Damage {
    /// Flip bits at (fraction of the length, bit).
    Flip(Vec<(u32, u8)>),
    /// Overwrite the `n`-th record's length field with a huge value.
    HugeLength(usize, u64),
    /// Overwrite 8 bytes anywhere with a huge value.
    HugeAnywhere(u32, u64),
    /// Cut the file.
    Truncate(u32),
}

fn damage() -> impl Strategy<Value = Damage> {
    let huge = prop_oneof![Just(u64::MAX), Just(1u64 << 62), Just(395_000_000_000_000_000), 1u64 << 20..1u64 << 40];
    prop_oneof![
        3 => proptest::collection::vec((any::<u32>(), 0u8..8), 1..4).prop_map(Damage::Flip),
        2 => (any::<usize>(), huge.clone()).prop_map(|(n, v)| Damage::HugeLength(n, v)),
        1 => (any::<u32>(), huge).prop_map(|(p, v)| Damage::HugeAnywhere(p, v)),
        1 => any::<u32>().prop_map(Damage::Truncate),
    ]
}

fn at(len: usize, frac: u32) -> usize {
    (len as u64 * frac as u64 / (u32::MAX as u64 + 1)) as usize
}

fn damaged(bytes: &[u8], d: &Damage) -> Vec<u8> {
    let mut b = bytes.to_vec();
    match d {
        Damage::Flip(flips) => {
            for &(p, bit) in flips {
                let i = at(b.len(), p);
                b[i] ^= 1 << bit;
            }
        }
        Damage::HugeLength(n, v) => {
            let fields = length_fields(bytes);
            let o = fields[n % fields.len()];
            b[o..o + 8].copy_from_slice(&v.to_le_bytes());
        }
        Damage::HugeAnywhere(p, v) => {
            let o = at(b.len() - 8, *p);
            b[o..o + 8].copy_from_slice(&v.to_le_bytes());
        }
        Damage::Truncate(p) => b.truncate(at(b.len(), *p)),
    }
    b
}

proptest! {
    #![proptest_config(config(200))]

    /// Finding 4: a damaged trace (bits flipped, a length field overwritten with a huge value,
    /// cut) reads as the records before the damage, in order, none invented, with the damage and
    /// its offset reported; or, when the magic itself is hit, as "not MCAP". Never an abort.
    #[test]
    fn damaged_traces_read_up_to_the_damage(d in proptest::collection::vec(damage(), 1..3)) {
        let (bytes, n) = trace_bytes();
        let mut b = bytes.clone();
        for one in &d {
            b = damaged(&b, one);
        }
        match read_bytes(&b, "damaged") {
            Ok(t) => {
                prop_assert!(t.solves.len() <= *n);
                for (i, r) in t.solves.iter().enumerate() {
                    prop_assert_eq!(r.plan_sequence, i as u64 + 1, "records in order, none invented");
                }
                if let Some(damage) = &t.damage {
                    // At most the file's end: a cut between two records is reported there.
                    prop_assert!((damage.offset as usize) <= b.len().max(9));
                    prop_assert!(t.cut_short);
                    let expected = format!("at byte {}", damage.offset);
                    prop_assert!(t.cut_reason.as_deref().unwrap_or_default().contains(&expected));
                }
                if b != *bytes && t.solves.len() == *n && t.damage.is_none() {
                    // Only bytes no record depends on changed (timestamps, the summary's indexes).
                    prop_assert!(t.stats.is_some() || t.cut_short);
                }
            }
            Err(TraceReadError::NotMcap(_)) => prop_assert!(b.len() < 8 || b[..8] != bytes[..8]),
            Err(TraceReadError::NotCldnav(_)) => {}
            Err(e @ TraceReadError::Corrupt { .. }) => prop_assert!(false, "a CRC-checked record does not decode: {e}"),
            Err(e) => prop_assert!(false, "{e}"),
        }
    }
}

/// A cut exactly between two top-level records is reported at the cut, which is then the file's
/// end, as a cut and not as damage (a case of the property test above: the boundary is hit by 1
/// in some thousand random cuts, and CI hit it).
#[test]
fn a_cut_between_two_records_is_reported_at_the_end_of_the_file() {
    let (bytes, _) = trace_bytes();
    let fields = length_fields(bytes);
    assert!(fields.len() >= 3, "the trace has too few records to cut between: {}", fields.len());
    // A length field is one byte after its record's start.
    let cut = fields[fields.len() / 2] - 1;
    let t = read_bytes(&bytes[..cut], "cut").expect("a cut trace reads");
    let damage = t.damage.as_ref().expect("a cut trace reports its cut");
    assert_eq!(damage.offset as usize, cut);
    assert!(t.cut_short && !t.damaged(), "{:?}", t.damage);
}

/// A chunk whose opcode is damaged into one MCAP does not define (property-test case: 8 bytes of
/// 0xff over a message index's tail and the next chunk's opcode): MCAP readers skip unknown
/// records, which lost that chunk's solves unreported. It is reported as damage at the record.
#[test]
fn a_chunk_with_a_damaged_opcode_is_damage_not_a_gap() {
    let (bytes, n) = trace_bytes();
    let chunks: Vec<usize> = length_fields(bytes).into_iter().map(|f| f - 1).filter(|&p| bytes[p] == 0x06).collect();
    assert!(chunks.len() >= 2, "the trace has {} chunks", chunks.len());
    let at = chunks[chunks.len() / 2];
    let mut b = bytes.clone();
    b[at] = 0xff;
    let t = read_bytes(&b, "damaged opcode").expect("a damaged trace reads");
    let damage = t.damage.as_ref().expect("the damaged opcode is reported");
    assert_eq!(damage.offset as usize, at);
    assert!(t.damaged(), "{damage:?}");
    assert!(!t.solves.is_empty() && t.solves.len() < *n);
    for (i, r) in t.solves.iter().enumerate() {
        assert_eq!(r.plan_sequence, i as u64 + 1, "records in order, none skipped");
    }
}

/// The two files of the issue: two flipped bits that asked for ~395 PB (a chunk's length fields),
/// and a length field overwritten: a clean, typed damage report with the offset.
#[test]
fn every_length_field_overwritten_with_a_huge_value() {
    let (bytes, n) = trace_bytes();
    let fields = length_fields(bytes);
    assert!(fields.len() > 10, "several chunks and indexes: {}", fields.len());
    for (k, &o) in fields.iter().enumerate() {
        for v in [u64::MAX, 395_000_000_000_000_000, bytes.len() as u64] {
            let mut b = bytes.clone();
            b[o..o + 8].copy_from_slice(&v.to_le_bytes());
            let t = read_bytes(&b, "huge").unwrap_or_else(|e| panic!("record {k}: {e}"));
            let d = t.damage.as_ref().unwrap_or_else(|| panic!("record {k} at {}: damage reported", o - 1));
            assert_eq!(d.offset as usize, o - 1, "the damaged record's offset");
            assert!(matches!(d.kind, DamageKind::LengthBeyondFile { .. }), "{d}");
            assert!(t.damaged() && t.solves.len() <= *n);
        }
    }
}

/// Printable text with the CSV's own characters over-represented.
fn csv_text() -> impl Strategy<Value = String> {
    proptest::collection::vec(
        prop_oneof![
            4 => prop::sample::select(vec![",", "\n", " ", "#", "\"", "-", ".", "e", "1", "0", "nan", "inf", "s1", "s2", "cnn"]).prop_map(str::to_string),
            1 => any::<char>().prop_map(|c| c.to_string()),
        ],
        0..80,
    )
    .prop_map(|v| v.concat())
}

proptest! {
    #![proptest_config(config(300))]

    /// The fits' CSV readers on random text behind a valid header, and on a valid file with
    /// random edits: rows, or an error naming the line; a fit of whatever was read.
    #[test]
    fn csv_readers_on_random_text(body in csv_text(), header in any::<bool>(), cut in any::<u16>()) {
        let sc = Scenario::load("factory").expect("factory");
        let channel = format!("{}{body}", if header { format!("{}\n", CHANNEL_COLUMNS.join(",")) } else { String::new() });
        match parse_channel_samples(&channel, &sc.mission.sensors) {
            Ok(rows) => prop_assert!(!rows.is_empty()),
            Err(e) => prop_assert!(e.to_string().starts_with("line "), "{e}"),
        }
        let valid = "model,samples,error\ncnn,100,0.3\ncnn,200,0.2\nsvm,100,0.5\nsvm,400,0.2\n";
        let p = (valid.len() * cut as usize / u16::MAX as usize).min(valid.len());
        let learning = format!("{}{body}{}", &valid[..p], &valid[p..]);
        match parse_learning_results(&learning) {
            Ok(rows) => {
                let _ = fit_learning(&rows);
            }
            Err(e) => prop_assert!(e.to_string().starts_with("line "), "{e}"),
        }
    }
}
