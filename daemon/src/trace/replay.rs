//! Re-solving every record of a trace, with the recorded configuration or a changed one, and
//! measuring how far the new plans are from the recorded ones.

use serde::Serialize;

use super::reader::Trace;
use crate::planner::mission::Mission;
use crate::planner::{Planner, Snapshot, WarmStart};

/// How one record's re-solve compares.
#[derive(Debug, Clone, Serialize)]
pub struct RecordDiff {
    /// The plan's sequence number.
    pub plan_sequence: u64,
    /// Largest absolute difference over states and controls.
    pub max_abs_diff: f64,
    /// Recorded and new status.
    pub status: (String, String),
}

/// The replay's result.
#[derive(Debug, Clone, Serialize)]
pub struct ReplayReport {
    /// Records re-solved (records whose input was refused are skipped).
    pub replayed: usize,
    /// Records skipped (refused input, or no configuration for their version).
    pub skipped: usize,
    /// Largest difference over all records.
    pub max_abs_diff: f64,
    /// Records whose status changed.
    pub status_changes: usize,
    /// Per record.
    pub records: Vec<RecordDiff>,
}

/// Re-solves every record whose state was planned, with `change` applied to the recorded
/// mission in force (identity for an exact replay).
pub fn replay(trace: &Trace, change: impl Fn(&mut Mission)) -> ReplayReport {
    let mut planner = Planner::new();
    let mut records = Vec::new();
    let mut skipped = 0;
    for rec in &trace.solves {
        let (Some(state), Some(mission)) = (rec.state, trace.configs.get(&rec.config_version)) else {
            skipped += 1;
            continue;
        };
        let mut mission = mission.clone();
        change(&mut mission);
        let snapshot = Snapshot { state, obstacles: &rec.obstacles, mission: &mission, ledger: &rec.ledger };
        let mut warm = WarmStart::from_state(&rec.warm);
        let out = planner.plan(&snapshot, &mut warm);
        let old = &rec.outcome.plan;
        let new = &out.plan;
        let mut diff: f64 = if old.states.len() == new.states.len() { 0.0 } else { f64::INFINITY };
        for (a, b) in old.states.iter().zip(&new.states) {
            for i in 0..3 {
                diff = diff.max((a[i] - b[i]).abs());
            }
        }
        for (a, b) in old.controls.iter().zip(&new.controls) {
            for i in 0..2 {
                diff = diff.max((a[i] - b[i]).abs());
            }
        }
        records.push(RecordDiff {
            plan_sequence: rec.plan_sequence,
            max_abs_diff: diff,
            status: (rec.outcome.status.name().to_string(), out.status.name().to_string()),
        });
    }
    ReplayReport {
        replayed: records.len(),
        skipped,
        max_abs_diff: records.iter().map(|r| r.max_abs_diff).fold(0.0, f64::max),
        status_changes: records.iter().filter(|r| r.status.0 != r.status.1).count(),
        records,
    }
}
