//! What one trace record holds.

use serde::{Deserialize, Serialize};

use crate::model::geometry::ConvexPolygon2;
use crate::model::learning::DataLedger;
use crate::planner::mission::Mission;
use crate::planner::{PlanOutcome, RobotState, WarmState};

/// The mission in force from `version` on.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ConfigRecord {
    /// Configuration version (the daemon increments it per applied control request).
    pub version: u64,
    /// The mission.
    pub mission: Mission,
}

/// One published plan with everything needed to re-run its solve.
#[derive(Debug, Clone, Serialize, Deserialize)]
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
    /// The data ledger the planner saw.
    pub ledger: DataLedger,
    /// The warm start the planner saw.
    pub warm: WarmState,
    /// The outcome: status, plan and diagnostics.
    pub outcome: PlanOutcome,
}

/// The writer's counts, written at shutdown.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TraceStats {
    /// Solve records written.
    pub solves_written: u64,
    /// Solve records dropped because the queue was full.
    pub solves_dropped: u64,
    /// Configuration records written.
    pub configs_written: u64,
    /// Bytes of the file.
    pub bytes: u64,
}
