//! Reading a trace back, also one cut short (the process killed, the disk full) or damaged (bits
//! flipped on disk, a length field overwritten): every message of the intact chunks before the
//! first damaged record is read, and the damage is reported with its byte offset.
//!
//! Nothing a file says is trusted before it is bounded by the file itself. The mcap crate's
//! `MessageStream` allocates what a chunk's length fields say (a trace with two flipped bits asked
//! for ~395 PB and aborted the reader), so the file is read in three layers of our own:
//! 1. a walk over the top-level records (opcode, length, body): every length must fit in what is
//!    left of the file, or the walk stops there, with the record's offset;
//! 2. the records the walk accepted go through mcap's sans-I/O `LinearReader`, fed from memory
//!    no faster than the file has bytes, with a record length limit ([`MAX_RECORD_BYTES`]) and
//!    chunk CRCs checked *before* a chunk's records are yielded (so a chunk whose compressed or
//!    uncompressed bytes were damaged yields nothing), and the data section's CRC;
//! 3. the only records used, `Channel` and `Message`, are decoded here with bounds checks (the
//!    crate's record parser pre-allocates counts read from the file).
//!
//! No panic of the mcap crate is caught anywhere: with these bounds none was found (the
//! property tests in `daemon/tests/files_hostile.rs` and the `trace_read` fuzz target).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::outcome_brief::OutcomeBrief;
use super::record::{ConfigRecord, SolveRecord, TraceStats, TOPIC_CONFIG, TOPIC_SOLVE, TOPIC_STATS};
use crate::planner::mission::Mission;
use crate::planner::PlanOutcome;

/// The largest record (and the largest chunk, compressed or not) a trace may hold. Our writer
/// closes chunks at 256 KiB, and one record is a few kB; this bounds what a damaged length field
/// can make the reader allocate.
pub const MAX_RECORD_BYTES: usize = 64 << 20;

/// A trace read back.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Missions by configuration version.
    pub configs: BTreeMap<u64, Mission>,
    /// Solve records in file order.
    pub solves: Vec<SolveRecord>,
    /// The writer's counts (absent in a trace cut short).
    pub stats: Option<TraceStats>,
    /// The robot the file is of, from its `cldnav` metadata record (absent in traces that have
    /// none: the simulator's, and those written before it existed).
    pub robot: Option<String>,
    /// Whether the file ends early (no summary, or a damaged record).
    pub cut_short: bool,
    /// What ended the read early, if anything.
    pub cut_reason: Option<String>,
    /// Where reading stopped and why, when it stopped before the end of the data: a file cut
    /// short (`DamageKind::Truncated`) or damaged (anything else).
    pub damage: Option<TraceDamage>,
}

impl Trace {
    /// Whether the file is damaged (not merely cut short): something inside it is wrong.
    pub fn damaged(&self) -> bool {
        self.damage.as_ref().is_some_and(|d| !matches!(d.kind, DamageKind::Truncated))
    }
}

/// Where a trace stops being readable.
#[derive(Debug, Clone, thiserror::Error)]
#[error("at byte {offset} (record {opcode:#04x}): {kind}")]
pub struct TraceDamage {
    /// Byte offset of the top-level record where reading stopped.
    pub offset: u64,
    /// That record's opcode (0 when the file ends before one).
    pub opcode: u8,
    /// What is wrong there.
    #[source]
    pub kind: DamageKind,
}

/// What is wrong at a [`TraceDamage`]'s offset.
#[derive(Debug, Clone, thiserror::Error)]
pub enum DamageKind {
    /// The file ends inside a record: the file was cut short (killed writer, full disk).
    #[error("the file ends inside this record (cut short)")]
    Truncated,
    /// A record's length runs past the end of a file that was written to its end (it ends with
    /// the end magic): the length field is damaged.
    #[error("record length {len} runs past the end of the file ({available} bytes left)")]
    LengthBeyondFile {
        /// The length the record claims.
        len: u64,
        /// Bytes left in the file after the record's header.
        available: u64,
    },
    /// A chunk's records do not match their CRC.
    #[error("chunk CRC mismatch (stored {saved:#010x}, computed {calculated:#010x})")]
    BadChunkCrc {
        /// CRC stored in the chunk header.
        saved: u32,
        /// CRC of the chunk's uncompressed records.
        calculated: u32,
    },
    /// A `Channel` or `Message` record is shorter than its fields or names no known channel.
    #[error("malformed {what} record: {reason}")]
    Malformed {
        /// Which record.
        what: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Anything else the MCAP framing reports (a record over [`MAX_RECORD_BYTES`], an unknown
    /// compression, a decompression error, the data section's CRC).
    #[error("{0}")]
    Mcap(#[source] Arc<mcap::McapError>),
}

/// Why a trace cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum TraceReadError {
    /// The file could not be read.
    #[error("cannot read {path}")]
    Io {
        /// The path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not an MCAP file.
    #[error("{0} is not an MCAP file (bad magic)")]
    NotMcap(String),
    /// A directory without trace files.
    #[error("{0} holds no trace files (cldnav-*.mcap)")]
    EmptyDir(String),
    /// An MCAP file without cldnav records.
    #[error("{0} holds no cldnav records (no {TOPIC_SOLVE} or {TOPIC_CONFIG} messages)")]
    NotCldnav(String),
    /// A cldnav record that does not decode.
    #[error("{path}: record {index} on {topic} does not decode: {reason}")]
    Corrupt {
        /// The path.
        path: String,
        /// Topic.
        topic: String,
        /// Index of the message in the file.
        index: usize,
        /// The decoding error.
        reason: String,
    },
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";
const OP_FOOTER: u8 = 0x02;
const OP_CHUNK: u8 = 0x06;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_METADATA: u8 = 0x0c;
/// The opcodes MCAP defines (header 0x01 to data end 0x0f); the mcap crate writes only these.
const MCAP_OPCODES: std::ops::RangeInclusive<u8> = 0x01..=0x0f;
/// Opcode and length in front of every record.
const RECORD_HEADER: usize = 9;

/// One top-level record the walk accepted.
#[derive(Debug, Clone, Copy)]
struct TopRecord {
    offset: usize,
    opcode: u8,
}

/// The top-level walk: the records whose lengths fit in the file, where they end, whether the
/// file reached its footer, and where the walk stopped if it did not.
struct Walk {
    records: Vec<TopRecord>,
    /// End of the last accepted record.
    end: usize,
    complete: bool,
    stop: Option<TraceDamage>,
}

fn le_u64(b: &[u8]) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(..8)?.try_into().ok()?))
}

fn le_u32(b: &[u8]) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(..4)?.try_into().ok()?))
}

fn le_u16(b: &[u8]) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(..2)?.try_into().ok()?))
}

fn walk(bytes: &[u8]) -> Walk {
    let n = bytes.len();
    // Written to its end: a length that runs past it is damage, not a cut.
    let ends_with_magic = n >= 2 * MAGIC.len() && bytes.ends_with(MAGIC);
    let mut records = Vec::new();
    let mut pos = MAGIC.len();
    let stop = |offset: usize, opcode: u8, kind| Some(TraceDamage { offset: offset as u64, opcode, kind });
    loop {
        let Some(header) = bytes.get(pos..pos + RECORD_HEADER) else {
            let kind = if ends_with_magic {
                DamageKind::LengthBeyondFile { len: RECORD_HEADER as u64, available: (n - pos) as u64 }
            } else {
                DamageKind::Truncated
            };
            let opcode = bytes.get(pos).copied().unwrap_or(0);
            let s = if pos >= n { stop(pos, 0, DamageKind::Truncated) } else { stop(pos, opcode, kind) };
            return Walk { records, end: pos, complete: false, stop: s };
        };
        let opcode = header[0];
        if !MCAP_OPCODES.contains(&opcode) {
            // MCAP readers skip records they do not know; our writer writes none, so here one is
            // a damaged opcode, and skipping it would lose the records of a whole chunk unreported.
            let kind = DamageKind::Malformed { what: "record", reason: format!("opcode {opcode:#04x} is not MCAP's") };
            return Walk { records, end: pos, complete: false, stop: stop(pos, opcode, kind) };
        }
        let len = le_u64(&header[1..]).unwrap_or(u64::MAX);
        let available = (n - pos - RECORD_HEADER) as u64;
        if len > available {
            let kind =
                if ends_with_magic { DamageKind::LengthBeyondFile { len, available } } else { DamageKind::Truncated };
            return Walk { records, end: pos, complete: false, stop: stop(pos, opcode, kind) };
        }
        if opcode == OP_CHUNK {
            let body = bytes.get(pos + RECORD_HEADER..pos + RECORD_HEADER + len as usize).unwrap_or_default();
            if let Err(kind) = check_chunk(body) {
                return Walk { records, end: pos, complete: false, stop: stop(pos, opcode, kind) };
            }
        }
        records.push(TopRecord { offset: pos, opcode });
        // `len <= available` and `available < n`, so this neither overflows nor passes the end.
        pos += RECORD_HEADER + len as usize;
        if opcode == OP_FOOTER {
            // The end magic follows the footer; part of it is a cut, anything else is damage.
            let rest = bytes.get(pos..).unwrap_or_default();
            let s = if rest == MAGIC {
                None
            } else if MAGIC.starts_with(rest) {
                stop(pos, 0, DamageKind::Truncated)
            } else {
                let reason = format!("{} bytes after the footer are not the end magic", rest.len());
                stop(pos, 0, DamageKind::Malformed { what: "end magic", reason })
            };
            return Walk { records, end: pos, complete: s.is_none(), stop: s };
        }
    }
}

/// A chunk's framing, before the mcap crate reads it: the header and the records section fit in
/// the chunk, and in an uncompressed chunk every record fits in the records section. (mcap 0.26
/// subtracts an uncompressed chunk's record lengths from what is left of it unchecked: a record
/// longer than the rest overflowed, a panic found by the `trace_read` fuzz target.)
fn check_chunk(body: &[u8]) -> Result<(), DamageKind> {
    let bad = |reason: String| DamageKind::Malformed { what: "chunk", reason };
    let uncompressed = le_u64(body.get(16..).unwrap_or_default()).ok_or_else(|| bad("header cut short".into()))?;
    let name_len = le_u32(body.get(28..).unwrap_or_default()).ok_or_else(|| bad("header cut short".into()))?;
    let name_end = 32usize.saturating_add(name_len as usize);
    let compression = body.get(32..name_end).ok_or_else(|| bad(format!("compression name of {name_len} bytes")))?;
    let records_len = le_u64(body.get(name_end..).unwrap_or_default()).ok_or_else(|| bad("header cut short".into()))?;
    let records = body.get(name_end + 8..).unwrap_or_default();
    if records_len > records.len() as u64 {
        return Err(bad(format!("records section of {records_len} bytes in {} left", records.len())));
    }
    if uncompressed > MAX_RECORD_BYTES as u64 {
        return Err(bad(format!("uncompressed size {uncompressed} over the limit {MAX_RECORD_BYTES}")));
    }
    if compression.is_empty() {
        let mut rest = records.get(..records_len as usize).unwrap_or_default();
        while !rest.is_empty() {
            let len = le_u64(rest.get(1..).unwrap_or_default()).unwrap_or(u64::MAX);
            let available = (rest.len() as u64).saturating_sub(RECORD_HEADER as u64);
            if rest.len() < RECORD_HEADER || len > available {
                return Err(bad(format!("a record of {len} bytes in the {available} left of the chunk")));
            }
            rest = rest.get(RECORD_HEADER + len as usize..).unwrap_or_default();
        }
    }
    Ok(())
}

/// The top-level record holding byte `fed - 1`: where the framing reader was when it failed.
fn record_at(records: &[TopRecord], fed: usize) -> TopRecord {
    let i = records.partition_point(|r| r.offset < fed).saturating_sub(1);
    records.get(i).copied().unwrap_or(TopRecord { offset: MAGIC.len(), opcode: 0 })
}

/// A `Channel` record's id and topic.
fn channel(body: &[u8]) -> Result<(u16, String), DamageKind> {
    let bad = |reason: &str| DamageKind::Malformed { what: "channel", reason: reason.to_string() };
    let id = le_u16(body).ok_or_else(|| bad("shorter than its id"))?;
    let len = le_u32(body.get(4..).unwrap_or_default()).ok_or_else(|| bad("shorter than its topic length"))?;
    let topic = body.get(8..).and_then(|t| t.get(..len as usize)).ok_or_else(|| bad("topic runs past the record"))?;
    let topic = std::str::from_utf8(topic).map_err(|_| bad("topic is not UTF-8"))?;
    Ok((id, topic.to_string()))
}

/// A length-prefixed string at the start of `b`, and what follows it.
fn string(b: &[u8]) -> Option<(String, &[u8])> {
    let len = le_u32(b)? as usize;
    let text = b.get(4..)?.get(..len)?;
    Some((std::str::from_utf8(text).ok()?.to_string(), b.get(4 + len..)?))
}

/// A `Metadata` record's name and map.
fn metadata(body: &[u8]) -> Result<(String, BTreeMap<String, String>), DamageKind> {
    let bad = |reason: &str| DamageKind::Malformed { what: "metadata", reason: reason.to_string() };
    let (name, rest) = string(body).ok_or_else(|| bad("name runs past the record"))?;
    let len = le_u32(rest).ok_or_else(|| bad("shorter than its map length"))? as usize;
    let mut entries = rest.get(4..).and_then(|r| r.get(..len)).ok_or_else(|| bad("map runs past the record"))?;
    let mut map = BTreeMap::new();
    while !entries.is_empty() {
        let (k, r) = string(entries).ok_or_else(|| bad("a key runs past the map"))?;
        let (v, r) = string(r).ok_or_else(|| bad("a value runs past the map"))?;
        map.insert(k, v);
        entries = r;
    }
    Ok((name, map))
}

/// A `Message` record's channel id and data.
fn message(body: &[u8]) -> Result<(u16, &[u8]), DamageKind> {
    const HEADER: usize = 2 + 4 + 8 + 8;
    let id = le_u16(body).filter(|_| body.len() >= HEADER).ok_or_else(|| DamageKind::Malformed {
        what: "message",
        reason: format!("{} bytes, shorter than its {HEADER}-byte header", body.len()),
    })?;
    Ok((id, body.get(HEADER..).unwrap_or_default()))
}

/// A solve record; one written before briefs existed (every record then held its whole outcome)
/// gets its brief made from that outcome.
fn decode_solve(payload: &[u8]) -> Result<SolveRecord, String> {
    let first = match serde_json::from_slice::<SolveRecord>(payload) {
        Ok(rec) => return Ok(rec),
        Err(e) => e.to_string(),
    };
    let mut value: serde_json::Value = serde_json::from_slice(payload).map_err(|e| e.to_string())?;
    let Some(map) = value.as_object_mut().filter(|m| !m.contains_key("brief")) else { return Err(first) };
    let outcome: PlanOutcome =
        serde_json::from_value(map.get("outcome").cloned().ok_or(first)?).map_err(|e| e.to_string())?;
    map.insert("brief".into(), serde_json::to_value(OutcomeBrief::of(&outcome)).map_err(|e| e.to_string())?);
    serde_json::from_value(value).map_err(|e| e.to_string())
}

/// Reads a trace file.
pub fn read(path: &Path) -> Result<Trace, TraceReadError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| TraceReadError::Io { path: name.clone(), source })?;
    read_bytes(&bytes, &name)
}

/// The files a trace path stands for: the file itself, or a trace directory's files in time
/// order (`trace_dir.rs`); a directory without any is an error that names it.
pub fn trace_paths(path: &Path) -> Result<Vec<std::path::PathBuf>, TraceReadError> {
    let io = |source| TraceReadError::Io { path: path.display().to_string(), source };
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let files = super::trace_dir::trace_files(path).map_err(io)?;
    if files.is_empty() {
        return Err(TraceReadError::EmptyDir(path.display().to_string()));
    }
    Ok(files.into_iter().map(|(p, _)| p).collect())
}

/// Reads one file of a trace directory: as [`read`], except that a file with no record yet (a
/// daemon stopped at once, or killed before its first chunk) is an empty trace, not an error.
pub fn read_dir_file(path: &Path) -> Result<Trace, TraceReadError> {
    match read(path) {
        Err(TraceReadError::NotCldnav(_)) => Ok(Trace::default()),
        Err(TraceReadError::NotMcap(_)) if std::fs::metadata(path).is_ok_and(|m| m.len() < MAGIC.len() as u64) => {
            Ok(Trace { cut_short: true, cut_reason: Some("the file ends before its magic".into()), ..Trace::default() })
        }
        other => other,
    }
}

/// Reads a trace from memory (`name` is used in errors).
pub fn read_bytes(bytes: &[u8], name: &str) -> Result<Trace, TraceReadError> {
    if !bytes.starts_with(MAGIC) {
        return Err(TraceReadError::NotMcap(name.to_string()));
    }
    let mut trace = Trace::default();
    let walk = walk(bytes);
    let mut damage = walk.stop.clone();
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_record_length_limit(MAX_RECORD_BYTES),
    );
    let data = &bytes[..walk.end];
    let mut fed = 0usize;
    let mut topics: BTreeMap<u16, String> = BTreeMap::new();
    let mut index = 0usize;
    let mut seen_cldnav = false;
    let fail = |kind: DamageKind, fed: usize| {
        let r = record_at(&walk.records, fed);
        TraceDamage { offset: r.offset as u64, opcode: r.opcode, kind }
    };
    while let Some(event) = reader.next_event() {
        let (opcode, body) = match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                // Never more than the file has: the request is a hint taken from the file.
                let take = need.min(data.len() - fed);
                reader.insert(take).copy_from_slice(&data[fed..fed + take]);
                reader.notify_read(take);
                fed += take;
                continue;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => (opcode, data),
            Err(e) => {
                let kind = match e {
                    mcap::McapError::BadChunkCrc { saved, calculated } => DamageKind::BadChunkCrc { saved, calculated },
                    // Every byte the walk accepted was fed: the reader wanted the record the walk
                    // stopped at; that stop says more.
                    mcap::McapError::UnexpectedEof if damage.is_some() => break,
                    e => DamageKind::Mcap(Arc::new(e)),
                };
                damage = Some(fail(kind, fed));
                break;
            }
        };
        let parsed = match opcode {
            OP_CHANNEL => channel(body).map(|(id, topic)| {
                topics.entry(id).or_insert(topic);
                None
            }),
            OP_METADATA => metadata(body).map(|(name, map)| {
                if name == super::mcap_file::METADATA {
                    trace.robot = map.get("robot").cloned().or(trace.robot.take());
                }
                None
            }),
            OP_MESSAGE => message(body).map(Some),
            _ => Ok(None),
        };
        let (channel_id, payload) = match parsed {
            Ok(Some(m)) => m,
            Ok(None) => continue,
            Err(kind) => {
                damage = Some(fail(kind, fed));
                break;
            }
        };
        let Some(topic) = topics.get(&channel_id) else {
            let kind = DamageKind::Malformed { what: "message", reason: format!("unknown channel {channel_id}") };
            damage = Some(fail(kind, fed));
            break;
        };
        let this = index;
        index += 1;
        let corrupt = |reason: String| TraceReadError::Corrupt {
            path: name.to_string(),
            topic: topic.clone(),
            index: this,
            reason,
        };
        match topic.as_str() {
            TOPIC_CONFIG => {
                let rec: ConfigRecord = serde_json::from_slice(payload).map_err(|e| corrupt(e.to_string()))?;
                trace.configs.insert(rec.version, rec.mission);
                seen_cldnav = true;
            }
            TOPIC_SOLVE => {
                trace.solves.push(decode_solve(payload).map_err(corrupt)?);
                seen_cldnav = true;
            }
            TOPIC_STATS => {
                trace.stats = Some(serde_json::from_slice(payload).map_err(|e| corrupt(e.to_string()))?);
                seen_cldnav = true;
            }
            _ => {}
        }
    }
    match &damage {
        Some(d) => {
            trace.cut_short = true;
            trace.cut_reason = Some(d.to_string());
        }
        None if !walk.complete => {
            trace.cut_short = true;
            trace.cut_reason = Some("no summary section".into());
        }
        None => {}
    }
    trace.damage = damage;
    if !seen_cldnav && !trace.cut_short {
        return Err(TraceReadError::NotCldnav(name.to_string()));
    }
    Ok(trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal MCAP: magic, one record with `len` claimed, then `tail`.
    fn file(opcode: u8, len: u64, body: &[u8], tail: &[u8]) -> Vec<u8> {
        let mut b = MAGIC.to_vec();
        b.push(opcode);
        b.extend_from_slice(&len.to_le_bytes());
        b.extend_from_slice(body);
        b.extend_from_slice(tail);
        b
    }

    #[test]
    fn a_length_past_the_end_is_damage_in_a_whole_file_and_a_cut_otherwise() {
        let whole = file(0x01, 1 << 62, b"abc", MAGIC);
        let w = walk(&whole);
        assert!(
            matches!(w.stop, Some(TraceDamage { offset: 8, opcode: 1, kind: DamageKind::LengthBeyondFile { .. } })),
            "{:?}",
            w.stop
        );
        let cut = file(0x01, 100, b"abc", b"");
        assert!(matches!(walk(&cut).stop, Some(TraceDamage { offset: 8, kind: DamageKind::Truncated, .. })));
        let t = read_bytes(&cut, "cut").unwrap();
        assert!(t.cut_short && !t.damaged());
        let t = read_bytes(&whole, "whole").unwrap();
        assert!(t.damaged(), "{:?}", t.damage);
        assert!(t.cut_reason.unwrap_or_default().contains("at byte 8"));
    }

    /// The `trace_read` fuzz target's first find: an uncompressed chunk holding a record longer
    /// than the chunk made mcap 0.26 overflow a subtraction (a panic in debug builds).
    #[test]
    fn an_uncompressed_chunk_whose_record_runs_past_it_is_damage() {
        let mut chunk = Vec::new();
        chunk.extend_from_slice(&[0; 16]); // message start and end time
        chunk.extend_from_slice(&18u64.to_le_bytes()); // uncompressed size
        chunk.extend_from_slice(&0u32.to_le_bytes()); // no CRC
        chunk.extend_from_slice(&0u32.to_le_bytes()); // no compression
        chunk.extend_from_slice(&18u64.to_le_bytes()); // records section
        chunk.push(OP_MESSAGE);
        chunk.extend_from_slice(&1000u64.to_le_bytes()); // longer than the chunk
        chunk.extend_from_slice(&[0; 9]);
        // The bytes the record claims are in the file, after the chunk.
        let f = file(OP_CHUNK, chunk.len() as u64, &chunk, &[0; 1100]);
        let t = read_bytes(&f, "chunk").unwrap();
        assert!(
            matches!(
                &t.damage,
                Some(TraceDamage { offset: 8, opcode: OP_CHUNK, kind: DamageKind::Malformed { what: "chunk", .. } })
            ),
            "{:?}",
            t.damage
        );
        assert!(check_chunk(&chunk[..20]).is_err());
    }

    #[test]
    fn channel_and_message_records_are_bounds_checked() {
        assert!(channel(&[1, 0, 0, 0, 255, 255, 255, 255, b'x']).is_err());
        assert!(matches!(channel(&[1, 0, 0, 0, 1, 0, 0, 0, b'x']), Ok((1, t)) if t == "x"));
        assert!(message(&[0; 21]).is_err());
        let mut m = Vec::new();
        for part in [&b"cldnav"[..], b"robot", b"r1"] {
            m.extend_from_slice(&(part.len() as u32).to_le_bytes());
            m.extend_from_slice(part);
        }
        m.splice(10..10, 15u32.to_le_bytes());
        let (name, map) = metadata(&m).unwrap();
        assert_eq!((name.as_str(), map.get("robot").map(String::as_str)), ("cldnav", Some("r1")));
        assert!(metadata(&m[..m.len() - 1]).is_err());
        m[10] = 200;
        assert!(metadata(&m).is_err(), "a map longer than the record");
        assert!(matches!(message(&[0; 23]), Ok((0, d)) if d.len() == 1));
    }
}
