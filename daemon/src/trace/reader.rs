//! Reading a trace back, also one cut short (the process killed, the disk full): every message
//! of the completed chunks is read, up to the first damaged record.

use std::collections::BTreeMap;
use std::path::Path;

use super::record::{ConfigRecord, SolveRecord, TraceStats, TOPIC_CONFIG, TOPIC_SOLVE, TOPIC_STATS};
use crate::planner::mission::Mission;

/// A trace read back.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Missions by configuration version.
    pub configs: BTreeMap<u64, Mission>,
    /// Solve records in file order.
    pub solves: Vec<SolveRecord>,
    /// The writer's counts (absent in a trace cut short).
    pub stats: Option<TraceStats>,
    /// Whether the file ends early (no summary, or a damaged record).
    pub cut_short: bool,
    /// What ended the read early, if anything.
    pub cut_reason: Option<String>,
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

/// Reads a trace file.
pub fn read(path: &Path) -> Result<Trace, TraceReadError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| TraceReadError::Io { path: name.clone(), source })?;
    read_bytes(&bytes, &name)
}

/// Reads a trace from memory (`name` is used in errors).
pub fn read_bytes(bytes: &[u8], name: &str) -> Result<Trace, TraceReadError> {
    if !bytes.starts_with(MAGIC) {
        return Err(TraceReadError::NotMcap(name.to_string()));
    }
    let mut trace = Trace::default();
    match mcap::Summary::read(bytes) {
        Ok(Some(_)) => {}
        Ok(None) => {
            trace.cut_short = true;
            trace.cut_reason = Some("no summary section".into());
        }
        Err(e) => {
            trace.cut_short = true;
            trace.cut_reason = Some(format!("no readable summary: {e}"));
        }
    }
    let stream = mcap::MessageStream::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())
        .map_err(|_| TraceReadError::NotMcap(name.to_string()))?;
    let mut seen_cldnav = false;
    for (index, message) in stream.enumerate() {
        let message = match message {
            Ok(m) => m,
            Err(e) => {
                trace.cut_short = true;
                trace.cut_reason.get_or_insert(format!("stopped at message {index}: {e}"));
                break;
            }
        };
        let topic = message.channel.topic.as_str();
        let corrupt = |reason: String| TraceReadError::Corrupt {
            path: name.to_string(),
            topic: topic.to_string(),
            index,
            reason,
        };
        match topic {
            TOPIC_CONFIG => {
                let rec: ConfigRecord = serde_json::from_slice(&message.data).map_err(|e| corrupt(e.to_string()))?;
                trace.configs.insert(rec.version, rec.mission);
                seen_cldnav = true;
            }
            TOPIC_SOLVE => {
                let rec: SolveRecord = serde_json::from_slice(&message.data).map_err(|e| corrupt(e.to_string()))?;
                trace.solves.push(rec);
                seen_cldnav = true;
            }
            TOPIC_STATS => {
                trace.stats = Some(serde_json::from_slice(&message.data).map_err(|e| corrupt(e.to_string()))?);
            }
            _ => {}
        }
    }
    if !seen_cldnav && !trace.cut_short {
        return Err(TraceReadError::NotCldnav(name.to_string()));
    }
    Ok(trace)
}
