//! The planner: one receding-horizon replan as a sequence of convex conic programs (MM),
//! seeded by a collision-free guide, certified against the true shapes by parry.
//!
//! [`Planner::plan`] is pure (no I/O, no clock reads except for timing, no globals): the
//! daemon, the simulator, `cldnav solve` and trace replay all call it the same way.
//!
//! One replan, top-down: `mm` (the loop) builds a `context` (what stays fixed during the
//! replan), asks `seeds` for its starting point (guide path in `guide`, reference in
//! [`reference`](mod@reference)), stamps the [`scheme`]'s terms at each iterate, with
//! `collision` deciding what the collision model keeps, and checks the result with [`verify`]
//! (at the steps) and [`between_steps`] (between them); a plan that fails gives way to braking
//! or, when a mover is predicted to strike the braking plan, an escape (`fallback`). Every obstacle is seen as predicted to
//! each step's time from its motion (`model::motion::ObstacleTrack`; docs/moving-obstacles.md).
//! `outcome` holds what it returns, [`settings`] the knobs. A robot that already touches an
//! obstacle skips MM: `recovery` plans its way out ([`PlanStatus::InCollision`]).

pub mod between_steps;
pub mod blocked_passages;
mod collision;
mod context;
mod deadline;
mod fallback;
pub(crate) mod guide;
pub mod limits;
pub mod mission;
mod mm;
mod outcome;
pub mod progress;
mod reach;
mod recovery;
pub mod reference;
mod reverse;
pub mod scheme;
mod seeds;
pub mod settings;
pub mod verify;

pub use deadline::DeadlineReport;
pub use recovery::CONTACT_TOLERANCE;

pub use outcome::{
    Diagnostics, MmIteration, ObjectiveBreakdown, Plan, PlanOutcome, PlanStatus, SeedKind, SolverOutcome, StatusKind,
    UnknownSolverOutcome,
};

use crate::model::geometry::ConvexPolygon2;
use crate::model::kinematics::{Control, State};
use crate::model::learning::DataLedger;
use crate::model::motion::ObstacleMotion;
use crate::problem::builder::ProgramBuilder;
use mission::Mission;
use serde::Serialize;

/// The robot's measured state at a replan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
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
    /// The newest obstacles, world frame, as sampled at `obstacles_time_s`.
    pub obstacles: &'a [ConvexPolygon2],
    /// The motion of each obstacle, in the order of `obstacles`, valid at `obstacles_time_s`.
    /// Empty means every obstacle is static (see [`motion_of`](crate::model::motion::motion_of)).
    pub motions: &'a [ObstacleMotion],
    /// When the obstacles were sampled, seconds on the state's clock (`state.time_s`); the
    /// planner predicts obstacle `i` at step `h` to `state.time_s + h T0 - obstacles_time_s`
    /// after its sample.
    pub obstacles_time_s: f64,
    /// The mission in force.
    pub mission: &'a Mission,
    /// Data collected so far on this mission.
    pub ledger: &'a DataLedger,
}

impl<'a> Snapshot<'a> {
    /// A snapshot of a static world: no obstacle moves, and the obstacles hold at the state's
    /// time.
    pub fn new(
        state: RobotState,
        obstacles: &'a [ConvexPolygon2],
        mission: &'a Mission,
        ledger: &'a DataLedger,
    ) -> Self {
        Self { state, obstacles, motions: &[], obstacles_time_s: state.time_s, mission, ledger }
    }

    /// The same snapshot with obstacle motions sampled at `obstacles_time_s`.
    pub fn with_motions(self, motions: &'a [ObstacleMotion], obstacles_time_s: f64) -> Self {
        Self { motions, obstacles_time_s, ..self }
    }
}

/// What one replan leaves for the next: the previous controls (to shift by one step), the
/// progress along the reference, the progress monitor's samples over its window, whether a
/// detour along the guide is under way, and the guide graph (kept until the obstacles change).
#[derive(Debug, Clone, Default)]
pub struct WarmStart {
    previous: Option<(f64, Vec<Control>)>,
    progress: f64,
    monitor: progress::Monitor,
    detour: bool,
    guide: Option<guide::Guide>,
    blocked: Vec<blocked_passages::BlockedPassage>,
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
            progress_log: self.monitor.samples().to_vec(),
            detour: self.detour,
            waiting_since_s: self.monitor.waiting_since_s(),
            blocked_passages: self.blocked.clone(),
        }
    }

    /// A warm start from a recorded [`WarmState`].
    pub fn from_state(s: &WarmState) -> Self {
        Self {
            previous: s.previous_time_s.map(|t| (t, s.previous_controls.clone())),
            progress: s.progress,
            monitor: progress::Monitor::from_samples(&s.progress_log, s.waiting_since_s),
            detour: s.detour,
            guide: None,
            blocked: s.blocked_passages.clone(),
        }
    }
}

/// The recordable part of a [`WarmStart`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct WarmState {
    /// Time of the previous plan's state.
    pub previous_time_s: Option<f64>,
    /// The previous plan's controls.
    pub previous_controls: Vec<Control>,
    /// Progress along the reference, metres.
    pub progress: f64,
    /// The progress monitor's samples, oldest first (empty in traces written before it).
    #[serde(default)]
    pub progress_log: Vec<progress::ProgressSample>,
    /// Whether the replans track the guide's path instead of the reference (a detour after a
    /// standstill; false in traces written before it).
    #[serde(default)]
    pub detour: bool,
    /// Since when the robot has waited for movers, seconds (absent while it does not, and in
    /// traces written before the wait had a cap).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waiting_since_s: Option<f64>,
    /// Passages the robot failed to pass, closed to the guide (`planner::blocked_passages`;
    /// absent while there are none, and in traces written before them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub blocked_passages: Vec<blocked_passages::BlockedPassage>,
}

/// Solves replans; keeps the program builder's allocations between them, and the estimate of
/// an MM iteration's time that the deadline is planned with.
#[derive(Debug, Default)]
pub struct Planner {
    program: ProgramBuilder,
    estimate: deadline::IterationEstimate,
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

    /// One replan from `snapshot`, warm-started from (and updating) `warm`, within the
    /// mission's deadline ([`settings::PlannerSettings::deadline`]). Its
    /// `diagnostics.solve_ms` is the wall time of the whole call, releasing the replan's
    /// working memory included; `diagnostics.deadline` says whether the deadline cut MM short
    /// and whether the call overran it.
    ///
    /// One cold replan from the start of the built-in `factory` scene:
    ///
    /// ```
    /// use cldnav::planner::{PlanStatus, Planner, Snapshot, WarmStart};
    /// use cldnav::scenario::Scenario;
    ///
    /// let sc = Scenario::load("factory")?;
    /// let ledger = sc.mission.empty_ledger(); // nothing collected yet
    /// let snapshot = Snapshot::new(sc.start_state(), &sc.obstacles, &sc.mission, &ledger);
    /// let mut planner = Planner::new();
    /// let mut warm = WarmStart::default(); // no previous plan
    /// let outcome = planner.plan(&snapshot, &mut warm);
    ///
    /// // A plan to follow (`Degraded` if MM stopped early), verified against the true shapes.
    /// assert!(matches!(outcome.status, PlanStatus::Ok | PlanStatus::Degraded), "{:?}", outcome.status);
    /// let h = sc.mission.settings.horizon;
    /// assert_eq!(outcome.plan.controls.len(), h);
    /// assert_eq!(outcome.plan.states.len(), h + 1);
    /// assert!(outcome.plan.clearance.iter().all(|c| *c >= sc.mission.settings.d_min));
    /// let [v, omega] = outcome.plan.controls[0]; // what the robot applies for one step T0
    /// assert!(v > 0.0 && omega.is_finite(), "it drives off towards the goal");
    /// // The next replan, from the next state, is warm-started from `warm`.
    /// # Ok::<(), cldnav::scenario::ScenarioError>(())
    /// ```
    pub fn plan(&mut self, snapshot: &Snapshot<'_>, warm: &mut WarmStart) -> PlanOutcome {
        let started = std::time::Instant::now();
        let mut budget = deadline::Budget::new(started, snapshot.mission.settings.deadline(), self.estimate);
        let mut outcome = mm::replan(&mut self.program, snapshot, warm, &mut budget);
        match outcome.diagnostics.iterations.first() {
            Some(first) => self.estimate.observe_first(first.solve_ms),
            None => self.estimate.decay(),
        }
        self.estimate.observe_solves(&budget);
        let d = &mut outcome.diagnostics;
        d.solve_ms = started.elapsed().as_secs_f64() * 1e3;
        d.deadline.deadline_ms = budget.deadline_ms();
        d.deadline.overran = budget.overran();
        outcome
    }
}
