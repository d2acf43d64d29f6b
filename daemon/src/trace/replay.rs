//! Re-solving every record of a trace, with the recorded configuration or a changed one:
//! measuring how far the new plans are from the recorded ones where a record holds its plan, and
//! regenerating the plans a trace omits, each checked bit for bit against its recorded digest.

use serde::Serialize;

use super::plan_digest::plan_digest;
use super::reader::Trace;
use super::record::SolveRecord;
use crate::model::kinematics::Control;
use crate::planner::mission::Mission;
use crate::planner::settings::Deadline;
use crate::planner::{Plan, PlanOutcome, Planner, RobotState, Snapshot, WarmStart, WarmState};

/// How one record's re-solve compares.
#[derive(Debug, Clone, Serialize)]
pub struct RecordDiff {
    /// The plan's sequence number.
    pub plan_sequence: u64,
    /// Whether the record held its plan (compared number by number) or not (regenerated, and
    /// checked against the digest alone).
    pub regenerated: bool,
    /// Largest absolute difference over states and controls (0 for a regenerated plan whose
    /// digest matches, infinite for one whose digest does not).
    pub max_abs_diff: f64,
    /// Whether the new plan is the recorded one bit for bit (its digest is the recorded digest).
    pub exact: bool,
    /// Recorded and new status.
    pub status: (String, String),
}

/// The replay's result.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ReplayReport {
    /// Records re-solved (records whose input was refused are skipped).
    pub replayed: usize,
    /// Of them, records that held their plan: compared number by number.
    pub compared: usize,
    /// Of them, records whose plan the trace omitted: regenerated, checked by digest.
    pub regenerated: usize,
    /// Replayed records whose new plan is the recorded one bit for bit (same digest).
    pub exact: usize,
    /// Records skipped (refused input, or no configuration for their version).
    pub skipped: usize,
    /// Records not re-solved because what the file recorded is not something the planner can
    /// take (a mission outside the scenario ranges, a non-finite state, a ledger of the wrong
    /// shape): a crafted or foreign file, since a trace we wrote holds only accepted input.
    pub refused: usize,
    /// Why, for the first few of them.
    pub refusals: Vec<String>,
    /// Largest difference over the compared records.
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

impl ReplayReport {
    /// Adds the report of the next file of a directory.
    pub fn merge(&mut self, other: ReplayReport) {
        self.replayed += other.replayed;
        self.compared += other.compared;
        self.regenerated += other.regenerated;
        self.exact += other.exact;
        self.skipped += other.skipped;
        self.refused += other.refused;
        let room = 10usize.saturating_sub(self.refusals.len());
        self.refusals.extend(other.refusals.into_iter().take(room));
        self.max_abs_diff = self.max_abs_diff.max(other.max_abs_diff);
        self.status_changes += other.status_changes;
        self.deadline_cut += other.deadline_cut;
        self.records.extend(other.records);
    }
}

/// Largest absolute difference between two plans' states and controls (infinite when their
/// lengths differ).
fn plan_difference(old: &Plan, new: &Plan) -> f64 {
    if old.states.len() != new.states.len() || old.controls.len() != new.controls.len() {
        return f64::INFINITY;
    }
    let states = old.states.iter().zip(&new.states).flat_map(|(a, b)| a.iter().zip(b));
    let controls = old.controls.iter().zip(&new.controls).flat_map(|(a, b)| a.iter().zip(b));
    states.chain(controls).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

/// A mission change for a replay: `None` replays exactly.
pub type MissionChange<'a> = Option<&'a dyn Fn(&mut Mission)>;

/// The controls of the record before, recorded or regenerated, for a warm start that names
/// them (`SolveRecord::warm_controls_from`).
struct Chain {
    last: Option<(u64, Vec<Control>)>,
}

impl Chain {
    /// The warm start `rec` saw, its omitted controls filled in.
    fn warm(&self, rec: &SolveRecord) -> Result<WarmState, String> {
        let mut warm = rec.warm.clone();
        if let Some(from) = rec.warm_controls_from {
            match &self.last {
                Some((sequence, controls)) if *sequence == from => warm.previous_controls = controls.clone(),
                _ => {
                    return Err(format!(
                        "its warm start is plan {from}'s controls, and that plan is not the replayed record before it"
                    ))
                }
            }
        }
        Ok(warm)
    }
}

/// The mission `rec` is re-solved with: the recorded one in force, `change` applied, no
/// deadline, and a replan the deadline cut short held to the MM iterations it had.
fn mission_for(trace: &Trace, rec: &SolveRecord, change: MissionChange<'_>) -> Option<Mission> {
    let mut mission = trace.configs.get(&rec.config_version)?.clone();
    if let Some(c) = change {
        c(&mut mission);
    }
    if rec.brief.deadline.cut_short {
        mission.settings.max_mm_iterations = mission.settings.max_mm_iterations.min(rec.brief.mm_iterations);
    }
    // Replay reproduces plans, not timing: no deadline binds on a re-solve.
    mission.settings.deadline = Deadline::Off;
    Some(mission)
}

fn solve(
    planner: &mut Planner,
    rec: &SolveRecord,
    state: RobotState,
    mission: &Mission,
    warm: &WarmState,
) -> PlanOutcome {
    let snapshot = Snapshot::new(state, &rec.obstacles, mission, &rec.ledger)
        .with_motions(&rec.motions, rec.obstacles_time_s.unwrap_or(state.time_s));
    planner.plan(&snapshot, &mut WarmStart::from_state(warm))
}

/// Re-solves every record whose state was planned, exactly (`change` `None`) or with `change`
/// applied to the recorded mission in force: a record that holds its plan is compared with it,
/// one that does not has its plan regenerated and checked against the recorded digest. A warm
/// start that names the plan before it takes that plan's controls, recorded or regenerated with
/// the recorded mission (with a change, such plans are solved twice).
pub fn replay(trace: &Trace, change: MissionChange<'_>) -> ReplayReport {
    let mut planner = Planner::new();
    let mut original = Planner::new();
    let mut report = ReplayReport::default();
    let mut chain = Chain { last: None };
    for rec in &trace.solves {
        let recorded = rec.outcome.as_ref().map(|o| (rec.plan_sequence, o.plan.controls.clone()));
        let (Some(state), Some(mission)) = (rec.state, mission_for(trace, rec, change)) else {
            report.skipped += 1;
            chain.last = recorded;
            continue;
        };
        if rec.brief.deadline.cut_short {
            report.deadline_cut += 1;
            if rec.brief.mm_iterations == 0 {
                report.skipped += 1;
                chain.last = recorded;
                continue;
            }
        }
        let warm = chain.warm(rec);
        let checked = warm.and_then(|w| usable(&mission, rec, &w).map(|()| w));
        let warm = match checked {
            Ok(w) => w,
            Err(why) => {
                report.refused += 1;
                if report.refusals.len() < 10 {
                    report.refusals.push(format!("plan {}: {why}", rec.plan_sequence));
                }
                chain.last = recorded;
                continue;
            }
        };
        let out = solve(&mut planner, rec, state, &mission, &warm);
        chain.last = match (recorded, change) {
            (Some(r), _) => Some(r),
            (None, None) => Some((rec.plan_sequence, out.plan.controls.clone())),
            (None, Some(_)) => mission_for(trace, rec, None)
                .map(|m| (rec.plan_sequence, solve(&mut original, rec, state, &m, &warm).plan.controls)),
        };
        let exact = plan_digest(&out.plan) == rec.brief.plan_digest;
        let diff = match &rec.outcome {
            Some(old) => plan_difference(&old.plan, &out.plan),
            None if exact => 0.0,
            None => f64::INFINITY,
        };
        report.records.push(RecordDiff {
            plan_sequence: rec.plan_sequence,
            regenerated: rec.outcome.is_none(),
            max_abs_diff: diff,
            exact,
            status: (rec.brief.status.name().to_string(), out.status.name().to_string()),
        });
    }
    let r = &mut report;
    r.replayed = r.records.len();
    r.regenerated = r.records.iter().filter(|d| d.regenerated).count();
    r.compared = r.replayed - r.regenerated;
    r.exact = r.records.iter().filter(|d| d.exact).count();
    r.max_abs_diff = r.records.iter().filter(|d| !d.regenerated).map(|d| d.max_abs_diff).fold(0.0, f64::max);
    r.status_changes = r.records.iter().filter(|d| d.status.0 != d.status.1).count();
    report
}

/// Whether a record (with its mission, changes applied) is input the planner takes.
fn usable(mission: &Mission, rec: &SolveRecord, w: &WarmState) -> Result<(), String> {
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
    if !w.previous_time_s.is_none_or(f64::is_finite)
        || !w.progress.is_finite()
        || !w.previous_controls.iter().flatten().all(|v| v.is_finite())
    {
        return Err("the recorded warm start is not finite".into());
    }
    Ok(())
}
