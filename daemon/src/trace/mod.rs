//! The MCAP trace of every solve, and the offline tools that read it.
//!
//! Topics (all JSON-encoded, each with a JSON schema, so Foxglove opens the file without
//! plug-ins; the three `cldnav.*` schemas are derived from the record types, `schema.rs`):
//! - `/cldnav/config` (`cldnav.Config`): the mission in force, written once per change, with its
//!   version;
//! - `/cldnav/solve` (`cldnav.Solve`): one record per published plan: inputs (state, obstacles,
//!   config version, ledger, warm start), outputs (plan, status) and numbers (solve time, every
//!   MM iteration's merit and surrogate gap, each cost term, exact clearance, predicted rates);
//!   its numeric fields are plottable (e.g. `/cldnav/solve.diagnostics.solve_ms`);
//! - `/cldnav/scene` (`foxglove.SceneUpdate`): obstacles, the robot footprint, the planned path
//!   and the sensors, for the 3D panel;
//! - `/cldnav/trace_stats` (`cldnav.TraceStats`): records written and dropped, at shutdown.

pub(crate) mod foxglove;
pub mod live_view;
mod mcap_file;
mod outcome_brief;
pub mod parquet_export;
mod plan_digest;
pub mod reader;
pub mod record;
mod record_policy;
pub mod replay;
mod schema;
pub mod summary;
pub mod trace_dir;
pub mod writer;

pub use outcome_brief::OutcomeBrief;
pub use plan_digest::plan_digest;
pub use reader::{read, Trace, TraceReadError};
pub use record::{
    ConfigRecord, SolveEvent, SolveRecord, TraceStats, TOPIC_CONFIG, TOPIC_SCENE, TOPIC_SOLVE, TOPIC_STATS,
};
pub use record_policy::{RecordPolicy, RecordPolicyError};
pub use trace_dir::{Rotation, RotationError};
pub use writer::{TraceCompression, TraceError, TraceOptions, TraceWriter};

/// Feeds a [`TraceWriter`] from the daemon's solve events: a configuration record whenever the
/// version changes, a solve record per published plan.
pub struct DaemonTracer {
    writer: TraceWriter,
    last_config: Option<u64>,
}

impl DaemonTracer {
    /// Wraps a writer.
    pub fn new(writer: TraceWriter) -> Self {
        Self { writer, last_config: None }
    }

    /// Records one event.
    pub fn observe(&mut self, e: &SolveEvent<'_>) {
        if self.last_config != Some(e.config_version) {
            self.writer.config(ConfigRecord { version: e.config_version, mission: e.mission.clone() });
            self.last_config = Some(e.config_version);
        }
        let queued = self.writer.solve(SolveRecord::new(e, cldnav_schema::now_ns()));
        if !queued {
            tracing::warn!(dropped = self.writer.dropped(), "trace queue full: solve record dropped");
        }
    }

    /// The writer.
    pub fn writer(&self) -> &TraceWriter {
        &self.writer
    }

    /// Finishes the file.
    pub fn finish(self) -> Result<TraceStats, TraceError> {
        self.writer.finish()
    }
}
