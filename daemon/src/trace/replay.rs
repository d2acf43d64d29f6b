//! Re-solving every record of a trace, with the recorded configuration or a changed one, and
//! measuring how far the new plans are from the recorded ones.

use serde::Serialize;

use super::reader::Trace;
use crate::planner::mission::Mission;
use crate::planner::settings::Deadline;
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
    /// Records not re-solved because what the file recorded is not something the planner can
    /// take (a mission outside the scenario ranges, a non-finite state, a ledger of the wrong
    /// shape): a crafted or foreign file, since a trace we wrote holds only accepted input.
    pub refused: usize,
    /// Why, for the first few of them.
    pub refusals: Vec<String>,
    /// Largest difference over all records.
    pub max_abs_diff: f64,
    /// Records whose status changed.
    pub status_changes: usize,
    /// Records whose MM the deadline had cut short: they are re-solved with the iterations they
    /// had (the deadline itself lifted), which reproduces them unless Clarabel's own time limit
    /// stopped a solve; the ones cut before their first iteration are skipped.
    pub deadline_cut: usize,
    /// Per record.
    pub records: Vec<RecordDiff>,
}

/// Re-solves every record whose state was planned, with `change` applied to the recorded
/// mission in force (identity for an exact replay).
pub fn replay(trace: &Trace, change: impl Fn(&mut Mission)) -> ReplayReport {
    let mut planner = Planner::new();
    let mut records = Vec::new();
    let mut skipped = 0;
    let mut refusals = Vec::new();
    let mut refused = 0;
    let mut deadline_cut = 0;
    for rec in &trace.solves {
        let (Some(state), Some(mission)) = (rec.state, trace.configs.get(&rec.config_version)) else {
            skipped += 1;
            continue;
        };
        let mut mission = mission.clone();
        change(&mut mission);
        let cut = rec.outcome.diagnostics.deadline.cut_short;
        if cut {
            deadline_cut += 1;
            let ran = rec.outcome.diagnostics.iterations.len();
            if ran == 0 {
                skipped += 1;
                continue;
            }
            mission.settings.max_mm_iterations = mission.settings.max_mm_iterations.min(ran);
        }
        // Replay reproduces plans, not timing: no deadline binds on a re-solve.
        mission.settings.deadline = Deadline::Off;
        if let Err(why) = usable(&mission, rec) {
            refused += 1;
            if refusals.len() < 10 {
                refusals.push(format!("plan {}: {why}", rec.plan_sequence));
            }
            continue;
        }
        let snapshot = Snapshot::new(state, &rec.obstacles, &mission, &rec.ledger)
            .with_motions(&rec.motions, rec.obstacles_time_s.unwrap_or(state.time_s));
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
        refused,
        refusals,
        max_abs_diff: records.iter().map(|r| r.max_abs_diff).fold(0.0, f64::max),
        status_changes: records.iter().filter(|r| r.status.0 != r.status.1).count(),
        deadline_cut,
        records,
    }
}

/// Whether a record (with its mission, changes applied) is input the planner takes.
fn usable(mission: &Mission, rec: &super::record::SolveRecord) -> Result<(), String> {
    mission.validate().map_err(|e| e.to_string())?;
    let Some(state) = rec.state else { return Err("no state".into()) };
    if !state.pose.iter().chain(&state.control).chain([&state.time_s]).all(|v| v.is_finite()) {
        return Err("the recorded state is not finite".into());
    }
    let l = &rec.ledger;
    if l.bits_per_sensor.len() != mission.sensors.len() || l.samples_per_model.len() != mission.models.len() {
        return Err("the recorded ledger does not match the mission's sensors and models".into());
    }
    if !l.bits_per_sensor.iter().chain(&l.samples_per_model).all(|v| v.is_finite() && *v >= 0.0) {
        return Err("the recorded ledger holds negative or non-finite counts".into());
    }
    let w = &rec.warm;
    if !w.previous_time_s.is_none_or(f64::is_finite)
        || !w.progress.is_finite()
        || !w.previous_controls.iter().flatten().all(|v| v.is_finite())
    {
        return Err("the recorded warm start is not finite".into());
    }
    Ok(())
}
