//! The planner: one receding-horizon replan as a sequence of convex conic programs (MM),
//! seeded by a collision-free guide, certified against the true shapes by parry.
//!
//! [`Planner::plan`] is pure (no I/O, no clock reads except for timing, no globals): the
//! daemon, the simulator, `cldnav solve` and trace replay all call it the same way.

pub mod guide;
pub mod mission;
pub mod mm;
pub mod reference;
pub mod scheme;
pub mod settings;
pub mod verify;

use crate::model::geometry::ConvexPolygon2;
use crate::model::kinematics::{Control, State};
use crate::model::learning::DataLedger;
use crate::problem::builder::{ProgramBuilder, ProgramSize};
use mission::Mission;
use serde::Serialize;

/// The robot's measured state at a replan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct RobotState {
    /// Pose `(x, y, theta)`, world frame.
    pub pose: State,
    /// The control being applied now `(v, psi)`.
    pub control: Control,
    /// Time of the measurement, seconds (any epoch; used to shift the warm start).
    pub time_s: f64,
}

/// Everything one replan reads.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    /// The newest state.
    pub state: RobotState,
    /// The newest obstacles, world frame.
    pub obstacles: &'a [ConvexPolygon2],
    /// The mission in force.
    pub mission: &'a Mission,
    /// Data collected so far on this mission.
    pub ledger: &'a DataLedger,
}

/// How a replan ended (mirrors the wire statuses; the service adds `StaleInput`).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(tag = "status", content = "reason")]
pub enum PlanStatus {
    /// Converged within the iteration cap and verified.
    Ok,
    /// Verified, but MM stopped before converging (iteration cap or solver trouble).
    Degraded,
    /// No convex program could be solved from this state; a braking plan is attached.
    Infeasible,
    /// The plan failed verification against the true shapes; a braking plan is attached.
    Unsafe,
    /// The input cannot be planned from.
    BadInput(String),
}

impl PlanStatus {
    /// Short lowercase name.
    pub fn name(&self) -> &'static str {
        match self {
            PlanStatus::Ok => "ok",
            PlanStatus::Degraded => "degraded",
            PlanStatus::Infeasible => "infeasible",
            PlanStatus::Unsafe => "unsafe",
            PlanStatus::BadInput(_) => "bad_input",
        }
    }
}

/// A plan: states, controls and what is predicted along them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct Plan {
    /// `s_0 .. s_H`, exact rollout of the controls, world frame.
    pub states: Vec<State>,
    /// `u_0 .. u_{H-1}`.
    pub controls: Vec<Control>,
    /// Exact clearance of steps `1..=H` to the nearest obstacle (parry), metres.
    pub clearance: Vec<f64>,
    /// True spectral efficiency per sensor and step `1..=H`, bit/s/Hz.
    pub rates: Vec<Vec<f64>>,
}

/// The objective's terms at the returned plan (true values, normalised, unweighted) and the
/// weighted total.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct ObjectiveBreakdown {
    /// C0, tracking.
    pub c0: f64,
    /// C1, communication.
    pub c1: f64,
    /// C2, learning.
    pub c2: f64,
    /// C3, safety.
    pub c3: f64,
    /// Speed tracking.
    pub speed: f64,
    /// Control smoothness.
    pub smoothness: f64,
    /// Weighted sum of the active terms.
    pub total: f64,
}

/// One MM iteration's record.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct MmIteration {
    /// Clarabel's status.
    pub solver_status: String,
    /// Interior-point iterations.
    pub solver_iterations: u32,
    /// Whether the step was accepted.
    pub accepted: bool,
    /// True merit (objective plus safety-violation penalty) of the iterate after this iteration.
    pub merit: f64,
    /// True objective of the iterate after this iteration.
    pub objective: f64,
    /// The convex program's optimal value: the surrogate merit it predicts for its solution.
    pub predicted_merit: f64,
    /// Largest `|Gamma - Gamma~|` at the candidate, bit/s/Hz.
    pub surrogate_gap: f64,
    /// Trust-region half-width on positions used, metres.
    pub trust_position: f64,
    /// Wall time of the whole iteration (build, solve, roll out, evaluate), milliseconds.
    pub solve_ms: f64,
    /// Of which Clarabel (setup and solve), milliseconds.
    pub solver_ms: f64,
    /// Program size.
    pub size: ProgramSize,
}

/// Why and how the plan came out as it did.
#[derive(Debug, Clone, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct Diagnostics {
    /// Which seed started MM: `"warm"`, `"warm-brake"` or `"guide"`.
    pub seed: String,
    /// Every seed considered, with its true merit.
    pub seeds: Vec<(String, f64)>,
    /// Every MM iteration.
    pub iterations: Vec<MmIteration>,
    /// Whether MM met its stopping rule.
    pub converged: bool,
    /// The objective at the returned plan.
    pub objective: ObjectiveBreakdown,
    /// Obstacles within reach of the horizon / in the snapshot.
    pub obstacles_in_reach: usize,
    /// Total wall time of the replan, milliseconds.
    pub solve_ms: f64,
}

/// The result of one replan.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct PlanOutcome {
    /// How it ended.
    pub status: PlanStatus,
    /// The plan to follow (a braking plan when the status is `Unsafe` or `Infeasible`).
    pub plan: Plan,
    /// Numbers for logs, traces and benchmarks.
    pub diagnostics: Diagnostics,
}

/// What one replan leaves for the next: the previous controls (to shift by one step), the
/// progress along the reference, and the guide graph (kept until the obstacles change).
#[derive(Debug, Clone, Default)]
pub struct WarmStart {
    previous: Option<(f64, Vec<Control>)>,
    progress: f64,
    guide: Option<guide::Guide>,
}

impl WarmStart {
    /// Forgets the previous plan (for a new mission or a teleported robot).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// What a replan reads of the warm start besides the guide graph (which is rebuilt
    /// deterministically from the obstacles): enough to re-run a replan exactly.
    pub fn state(&self) -> WarmState {
        WarmState {
            previous_time_s: self.previous.as_ref().map(|p| p.0),
            previous_controls: self.previous.as_ref().map(|p| p.1.clone()).unwrap_or_default(),
            progress: self.progress,
        }
    }

    /// A warm start from a recorded [`WarmState`].
    pub fn from_state(s: &WarmState) -> Self {
        Self {
            previous: s.previous_time_s.map(|t| (t, s.previous_controls.clone())),
            progress: s.progress,
            guide: None,
        }
    }
}

/// The recordable part of a [`WarmStart`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct WarmState {
    /// Time of the previous plan's state.
    pub previous_time_s: Option<f64>,
    /// The previous plan's controls.
    pub previous_controls: Vec<Control>,
    /// Progress along the reference, metres.
    pub progress: f64,
}

/// Solves replans; keeps the program builder's allocations between them.
#[derive(Debug, Default)]
pub struct Planner {
    program: ProgramBuilder,
}

impl Planner {
    /// A planner.
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes every conic program solved from now on into `dir` (`None`: stop) in Clarabel's
    /// JSON format; the binary sets it from `CLDNAV_DUMP_PROGRAMS`.
    pub fn set_program_dump(&mut self, dir: Option<std::path::PathBuf>) {
        self.program.set_dump_dir(dir);
    }

    /// One replan from `snapshot`, warm-started from (and updating) `warm`. Its
    /// `diagnostics.solve_ms` is the wall time of the whole call, releasing the replan's
    /// working memory included.
    pub fn plan(&mut self, snapshot: &Snapshot<'_>, warm: &mut WarmStart) -> PlanOutcome {
        let started = std::time::Instant::now();
        let mut outcome = mm::plan(&mut self.program, snapshot, warm);
        outcome.diagnostics.solve_ms = started.elapsed().as_secs_f64() * 1e3;
        outcome
    }
}
