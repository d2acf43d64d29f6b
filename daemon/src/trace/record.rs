//! What one trace record holds, the topics it is written on, and the one place a solve record
//! is made from a solve (the daemon's tracer, the simulator and the bench all go through
//! [`SolveRecord::new`]).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::outcome_brief::OutcomeBrief;
use crate::model::geometry::ConvexPolygon2;
use crate::model::learning::DataLedger;
use crate::model::motion::ObstacleMotion;
use crate::planner::mission::Mission;
use crate::planner::{PlanOutcome, RobotState, WarmState};

/// Topic of the configuration records.
pub const TOPIC_CONFIG: &str = "/cldnav/config";
/// Topic of the solve records.
pub const TOPIC_SOLVE: &str = "/cldnav/solve";
/// Topic of the Foxglove scene.
pub const TOPIC_SCENE: &str = "/cldnav/scene";
/// Topic of the writer's statistics.
pub const TOPIC_STATS: &str = "/cldnav/trace_stats";

/// One published solve as its producer saw it, borrowed: what the daemon hands its observer
/// after every published plan, and what the simulator and the bench describe their solves with.
#[derive(Debug)]
pub struct SolveEvent<'a> {
    /// The state planned from (`None` when the input was refused before planning).
    pub state: Option<RobotState>,
    /// The obstacles in force.
    pub obstacles: &'a [ConvexPolygon2],
    /// Their motions (empty: all static), as in [`Snapshot::motions`](crate::planner::Snapshot).
    pub motions: &'a [ObstacleMotion],
    /// When the obstacles were sampled, on the state's clock.
    pub obstacles_time_s: f64,
    /// The mission in force.
    pub mission: &'a Mission,
    /// Its version.
    pub config_version: u64,
    /// The ledger the planner saw.
    pub ledger: &'a DataLedger,
    /// The warm start the planner saw (before the replan).
    pub warm: WarmState,
    /// The outcome (for refused input: a `BadInput`/`StaleInput` outcome with an empty plan).
    pub outcome: &'a PlanOutcome,
    /// The published plan's sequence number.
    pub plan_sequence: u64,
    /// The answered state's sequence number.
    pub state_sequence: u64,
}

/// The mission in force from `version` on.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct ConfigRecord {
    /// Configuration version (the daemon increments it per applied control request).
    pub version: u64,
    /// The mission.
    pub mission: Mission,
}

/// One published plan with everything needed to re-run its solve: the inputs, the outcome in
/// brief, and the outcome in full where the record keeps it.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct SolveRecord {
    /// The plan's sequence number.
    pub plan_sequence: u64,
    /// The answered state's sequence number.
    pub state_sequence: u64,
    /// When the record was made, ns since the Unix epoch (or simulated time).
    pub stamp_ns: u64,
    /// Configuration version in force.
    pub config_version: u64,
    /// The state planned from; `None` when the input was refused before planning.
    pub state: Option<RobotState>,
    /// The obstacles in force.
    pub obstacles: Vec<ConvexPolygon2>,
    /// Their motions; absent (empty) when every obstacle is static.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub motions: Vec<ObstacleMotion>,
    /// When the obstacles were sampled, on the state's clock; absent for a static world, where
    /// it does not matter (replay then takes the state's time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles_time_s: Option<f64>,
    /// The data ledger the planner saw.
    pub ledger: DataLedger,
    /// The warm start the planner saw; its `previous_controls` are left empty when
    /// `warm_controls_from` names the plan they are.
    pub warm: WarmState,
    /// The warm start's previous controls are those of this plan, the record before this one in
    /// the same file (as almost always: the warm start is the last published plan), and are not
    /// written twice. `trace replay` takes them from that record's plan, recorded or regenerated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_controls_from: Option<u64>,
    /// The outcome in brief: every record has it (in traces written before briefs existed the
    /// reader makes it from `outcome`).
    pub brief: OutcomeBrief,
    /// The outcome in full (status, plan, every diagnostic) when the record keeps it
    /// ([`RecordPolicy`](super::RecordPolicy)); absent otherwise: `trace replay` regenerates the
    /// plan from the inputs above and checks it against `brief.plan_digest`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outcome: Option<PlanOutcome>,
}

impl SolveRecord {
    /// The record of solve `e`, stamped `stamp_ns` (ns since the Unix epoch, or simulated time):
    /// every input and the outcome copied out of the borrowed event.
    pub fn new(e: &SolveEvent<'_>, stamp_ns: u64) -> Self {
        Self {
            plan_sequence: e.plan_sequence,
            state_sequence: e.state_sequence,
            stamp_ns,
            config_version: e.config_version,
            state: e.state,
            obstacles: e.obstacles.to_vec(),
            motions: e.motions.to_vec(),
            obstacles_time_s: (!e.motions.is_empty()).then_some(e.obstacles_time_s),
            ledger: e.ledger.clone(),
            warm: e.warm.clone(),
            warm_controls_from: None,
            brief: OutcomeBrief::of(e.outcome),
            outcome: Some(e.outcome.clone()),
        }
    }
}

/// The writer's counts, written at shutdown.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct TraceStats {
    /// Solve records written.
    pub solves_written: u64,
    /// Solve records dropped because the queue was full.
    pub solves_dropped: u64,
    /// Configuration records written.
    pub configs_written: u64,
    /// Solve records written with their full outcome (absent in traces from before briefs,
    /// where every record had it).
    #[serde(default)]
    pub plans_kept: u64,
    /// Foxglove scene messages written.
    #[serde(default)]
    pub scenes_written: u64,
    /// Bytes of the file (of the files, in the totals of a directory; 0 in the record written
    /// into a file, which cannot know its own size).
    pub bytes: u64,
    /// In the totals of a directory: files written and files removed by retention.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub files: u64,
    /// See `files`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub files_removed: u64,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}
