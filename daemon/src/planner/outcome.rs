//! What a replan returns: its status, the plan, and the diagnostics of its seeds and MM
//! iterations. Everything here is serialized into traces; field names and forms are kept so that
//! old traces still read.

use clarabel::solver::SolverStatus;
use serde::Serialize;

use crate::model::kinematics::{Control, State};
use crate::problem::builder::ProgramSize;
use crate::problem::CostSlot;

use super::deadline::DeadlineReport;
pub use super::progress::Progress;

/// How a replan ended (mirrors the wire statuses; the service adds `StaleInput`).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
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
    /// The robot's footprint already overlaps an obstacle at the measured state (pushed, or an
    /// obstacle appeared on it): the plan attached is a recovery plan (backing out towards free
    /// space where the robot can, braking otherwise), never a plan to follow as if all were
    /// well.
    InCollision,
    /// The input cannot be planned from.
    BadInput(String),
    /// The robot has not progressed towards its goal over the stall window, short of the goal,
    /// with no moving obstacle near to wait for (the progress monitor, `planner::progress`);
    /// the reason names the cause. The plan attached is the one the planner still recommends
    /// (it verified; MM converged or not).
    Stalled(String),
    /// MM's plan did not verify and braking is predicted to be struck by a moving obstacle: the
    /// plan attached is the escape that keeps the most predicted clearance (`planner::fallback`:
    /// driving on, turning away, reversing, or MM's own plan). The reason names the mover, the
    /// escape and the clearance it keeps, or says that no candidate is safe.
    Escape(String),
}

/// A plan status without its reason: what reports count and compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum StatusKind {
    /// [`PlanStatus::Ok`].
    Ok,
    /// [`PlanStatus::Degraded`].
    Degraded,
    /// [`PlanStatus::Infeasible`].
    Infeasible,
    /// [`PlanStatus::Unsafe`].
    Unsafe,
    /// [`PlanStatus::InCollision`].
    InCollision,
    /// [`PlanStatus::BadInput`].
    BadInput,
    /// [`PlanStatus::Stalled`].
    Stalled,
    /// [`PlanStatus::Escape`].
    Escape,
}

impl StatusKind {
    /// Short lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            StatusKind::Ok => "ok",
            StatusKind::Degraded => "degraded",
            StatusKind::Infeasible => "infeasible",
            StatusKind::Unsafe => "unsafe",
            StatusKind::InCollision => "in_collision",
            StatusKind::BadInput => "bad_input",
            StatusKind::Stalled => "stalled",
            StatusKind::Escape => "escape",
        }
    }
}

impl PlanStatus {
    /// The status without its reason.
    pub fn kind(&self) -> StatusKind {
        match self {
            PlanStatus::Ok => StatusKind::Ok,
            PlanStatus::Degraded => StatusKind::Degraded,
            PlanStatus::Infeasible => StatusKind::Infeasible,
            PlanStatus::Unsafe => StatusKind::Unsafe,
            PlanStatus::InCollision => StatusKind::InCollision,
            PlanStatus::BadInput(_) => StatusKind::BadInput,
            PlanStatus::Stalled(_) => StatusKind::Stalled,
            PlanStatus::Escape(_) => StatusKind::Escape,
        }
    }

    /// Short lowercase name.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
}

/// A plan: states, controls and what is predicted along them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Plan {
    /// `s_0 .. s_H`, exact rollout of the controls, world frame.
    pub states: Vec<State>,
    /// `u_0 .. u_{H-1}`.
    pub controls: Vec<Control>,
    /// Exact clearance of steps `1..=H` to the nearest obstacle (parry), metres.
    #[schemars(with = "Vec<Option<f64>>")] // infinite without obstacles: serde_json writes null
    #[serde(deserialize_with = "nulls_as_infinity")]
    pub clearance: Vec<f64>,
    /// True spectral efficiency per sensor and step `1..=H`, bit/s/Hz.
    pub rates: Vec<Vec<f64>>,
}

/// The objective's terms at the returned plan (true values, normalised, unweighted) and the
/// weighted total.
///
/// Each cost term reports into the slot its [`Term::slot`](crate::problem::Term::slot) names;
/// a term without a named slot ([`CostSlot::Other`]) adds its weighted value to `other` and to
/// `total`. `other` is left out of the serialized form while it is zero, so the breakdown of the
/// built-in schemes reads as before.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize, schemars::JsonSchema)]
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
    /// Weighted sum of the terms without a named slot (zero for the built-in schemes).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub other: f64,
}

fn is_false(v: &bool) -> bool {
    !*v
}

fn is_zero_count(v: &usize) -> bool {
    *v == 0
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl ObjectiveBreakdown {
    /// Reports a term's true, unweighted `value`: into its named slot, or (weighted) into
    /// `other`; `weight * value` is added to `total` either way.
    pub(crate) fn add(&mut self, slot: CostSlot, value: f64, weight: f64) {
        match slot {
            CostSlot::Tracking => self.c0 = value,
            CostSlot::Rate => self.c1 = value,
            CostSlot::Learning => self.c2 = value,
            CostSlot::Safety => self.c3 = value,
            CostSlot::Speed => self.speed = value,
            CostSlot::Smoothness => self.smoothness = value,
            CostSlot::Other => self.other += weight * value,
        }
        self.total += weight * value;
    }
}

/// serde_json writes a NaN or an infinity as `null` (JSON has neither), and a trace must read
/// back what it wrote: these two read `null` as the value that was written.
fn null_as_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(<Option<f64> as serde::Deserialize>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// See [`null_as_nan`]: a clearance is infinite only where there is no obstacle at all.
fn nulls_as_infinity<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let values = <Vec<Option<f64>> as serde::Deserialize>::deserialize(d)?;
    Ok(values.into_iter().map(|v| v.unwrap_or(f64::INFINITY)).collect())
}

/// One MM iteration's record.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct MmIteration {
    /// How the iteration's (last) solve ended.
    pub solver_status: SolverOutcome,
    /// Interior-point iterations.
    pub solver_iterations: u32,
    /// Whether the step was accepted.
    pub accepted: bool,
    /// True merit (objective plus safety-violation penalty) of the iterate after this iteration.
    pub merit: f64,
    /// True objective of the iterate after this iteration.
    pub objective: f64,
    /// The convex program's optimal value: the surrogate merit it predicts for its solution.
    #[schemars(with = "Option<f64>")] // NaN (written as null) when the solve failed
    #[serde(deserialize_with = "null_as_nan")]
    pub predicted_merit: f64,
    /// Largest `|Gamma - Gamma~|` at the candidate, bit/s/Hz.
    #[schemars(with = "Option<f64>")] // NaN (written as null) when the solve failed
    #[serde(deserialize_with = "null_as_nan")]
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

/// Which seed started MM (`planner::seeds`), or which recovery plan an `InCollision` replan
/// took (`planner::recovery`).
///
/// Serialized as its name, the string traces have always held for it ([`SeedKind::name`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub enum SeedKind {
    /// No seed: the replan ended before choosing one (bad input, or the service's stale
    /// input); written as the empty string.
    #[default]
    #[serde(rename = "")]
    NotChosen,
    /// A pure-pursuit rollout of the guide's collision-free path (always built).
    #[serde(rename = "guide")]
    Guide,
    /// A rollout of the guide's way round the other side of the first obstacle it bends around,
    /// built when the guide seed makes no progress or the robot has stood still for half the
    /// stall window.
    #[serde(rename = "guide-alt")]
    GuideAlt,
    /// The previous plan shifted by the elapsed steps, its tail continued along the guide
    /// (while the previous plan still covers the present).
    #[serde(rename = "warm")]
    Warm,
    /// The previous plan shifted by the elapsed steps, its tail braking (often the safe choice
    /// when what lies beyond the previous horizon is blocked).
    #[serde(rename = "warm-brake")]
    WarmBrake,
    /// The guide followed at half the nominal speed (built when a moving obstacle is within
    /// reach).
    #[serde(rename = "guide-slow")]
    GuideSlow,
    /// Braking from the applied control, that is waiting (built when a moving obstacle is
    /// within reach).
    #[serde(rename = "brake")]
    Brake,
    /// The guide followed to a stop short of the movers' predicted sweeps (built when a moving
    /// obstacle's sweep meets the guide's path within reach).
    #[serde(rename = "yield")]
    Yield,

    /// The reverse manoeuvre of a car that can reverse with its goal inside a turning circle
    /// (`planner::reverse`): preferred while it is safe, and published as it is when it verifies.
    #[serde(rename = "reverse")]
    Reverse,
    /// Recovery from inside an obstacle: driving straight forward out of it.
    #[serde(rename = "recovery-forward")]
    RecoveryForward,
    /// Recovery from inside an obstacle: reversing straight out of it.
    #[serde(rename = "recovery-reverse")]
    RecoveryReverse,
    /// Recovery from inside an obstacle when neither drive gets out: braking.
    #[serde(rename = "recovery-brake")]
    RecoveryBrake,
}

impl SeedKind {
    /// The name traces and reports write (`"warm-brake"`; empty for [`SeedKind::NotChosen`]).
    pub fn name(self) -> &'static str {
        match self {
            SeedKind::NotChosen => "",
            SeedKind::Guide => "guide",
            SeedKind::GuideAlt => "guide-alt",
            SeedKind::Warm => "warm",
            SeedKind::WarmBrake => "warm-brake",
            SeedKind::GuideSlow => "guide-slow",
            SeedKind::Brake => "brake",
            SeedKind::Yield => "yield",
            SeedKind::Reverse => "reverse",
            SeedKind::RecoveryForward => "recovery-forward",
            SeedKind::RecoveryReverse => "recovery-reverse",
            SeedKind::RecoveryBrake => "recovery-brake",
        }
    }
}

/// Why and how the plan came out as it did.
#[derive(Debug, Clone, PartialEq, Default, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Diagnostics {
    /// Which seed started MM (or which recovery plan was taken).
    pub seed: SeedKind,
    /// Every seed considered, with its true merit.
    pub seeds: Vec<(SeedKind, f64)>,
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
    /// Whether the replan tracked the guide's path instead of the reference (a detour after a
    /// standstill, `planner::seeds`).
    #[serde(default, skip_serializing_if = "is_false")]
    pub detour: bool,
    /// Passages closed to the guide so far on this mission, because the robot failed to pass
    /// them (`planner::blocked_passages`; absent while none is).
    #[serde(default, skip_serializing_if = "is_zero_count")]
    pub blocked_passages: usize,
    /// The progress monitor's judgement at this replan (`Unknown` in traces written before it).
    #[serde(default)]
    pub progress: Progress,
    /// The most (obstacle, step) pairs a stage left out of the program for
    /// `max_pairs_per_step` (absent when none was).
    #[serde(default, skip_serializing_if = "is_zero_count")]
    pub pairs_left_out: usize,
    /// Rounds of repair of a plan that dipped below `d_min` between two steps only (at most 3,
    /// each of at most 4 MM iterations; absent when none ran).
    #[serde(default, skip_serializing_if = "is_zero_count")]
    pub repair_rounds: usize,
    /// What the deadline did (absent from records made before deadlines existed).
    #[serde(default)]
    pub deadline: DeadlineReport,
}

/// The result of one replan.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct PlanOutcome {
    /// How it ended.
    pub status: PlanStatus,
    /// The plan to follow (a braking plan when the status is `Unsafe` or `Infeasible`, an escape
    /// when it is `Escape`, a recovery plan when it is `InCollision`).
    pub plan: Plan,
    /// Numbers for logs, traces and benchmarks.
    pub diagnostics: Diagnostics,
}

/// How the conic program of one MM iteration ended: Clarabel's status, or the message of
/// Clarabel's refusal to set the program up.
///
/// Printed and serialized as one string: the status's name (`"Solved"`, `"MaxIterations"`, ...)
/// or `"error: "` followed by the message.
#[derive(Debug, Clone, PartialEq)]
pub enum SolverOutcome {
    /// Clarabel ran and ended with this status.
    Status(SolverStatus),
    /// Clarabel could not set the program up; its message.
    Error(String),
}

/// Every status Clarabel reports, to read a status back from its name.
const STATUSES: [SolverStatus; 12] = [
    SolverStatus::Unsolved,
    SolverStatus::Solved,
    SolverStatus::PrimalInfeasible,
    SolverStatus::DualInfeasible,
    SolverStatus::AlmostSolved,
    SolverStatus::AlmostPrimalInfeasible,
    SolverStatus::AlmostDualInfeasible,
    SolverStatus::MaxIterations,
    SolverStatus::MaxTime,
    SolverStatus::NumericalError,
    SolverStatus::InsufficientProgress,
    SolverStatus::CallbackTerminated,
];

const ERROR_PREFIX: &str = "error: ";

impl SolverOutcome {
    /// Whether Clarabel ended `Solved` (not `AlmostSolved`).
    pub fn is_solved(&self) -> bool {
        matches!(self, SolverOutcome::Status(SolverStatus::Solved))
    }

    /// Whether Clarabel found the program primal infeasible (or almost).
    pub fn is_infeasible(&self) -> bool {
        matches!(self, SolverOutcome::Status(SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible))
    }

    /// Whether the solve was stopped for the deadline (`Budget::solver_stop_at` in
    /// `planner::deadline`; `MaxTime` in traces written before the stop was a callback).
    pub fn stopped_by_deadline(&self) -> bool {
        matches!(self, SolverOutcome::Status(SolverStatus::CallbackTerminated | SolverStatus::MaxTime))
    }

    /// Whether Clarabel gave up for insufficient progress.
    pub fn made_insufficient_progress(&self) -> bool {
        matches!(self, SolverOutcome::Status(SolverStatus::InsufficientProgress))
    }
}

impl std::fmt::Display for SolverOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolverOutcome::Status(s) => write!(f, "{s:?}"),
            SolverOutcome::Error(message) => write!(f, "{ERROR_PREFIX}{message}"),
        }
    }
}

/// A string that names no solver outcome.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown solver status \"{0}\"")]
pub struct UnknownSolverOutcome(pub String);

impl std::str::FromStr for SolverOutcome {
    type Err = UnknownSolverOutcome;

    /// Reads the string that `Display` prints.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if let Some(message) = s.strip_prefix(ERROR_PREFIX) {
            return Ok(SolverOutcome::Error(message.to_string()));
        }
        STATUSES
            .into_iter()
            .find(|status| format!("{status:?}") == s)
            .map(SolverOutcome::Status)
            .ok_or_else(|| UnknownSolverOutcome(s.to_string()))
    }
}

impl Serialize for SolverOutcome {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for SolverOutcome {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let s = String::deserialize(deserializer)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// The schema of the string `Display` prints: a status name, or `"error: "` and a message.
impl schemars::JsonSchema for SolverOutcome {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "SolverOutcome".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let names: Vec<String> = STATUSES.iter().map(|s| format!("{s:?}")).collect();
        schemars::json_schema!({
            "description": "Clarabel's status, or \"error: \" and the message of its refusal to set the program up",
            "type": "string",
            "anyOf": [{ "enum": names }, { "pattern": format!("^{ERROR_PREFIX}") }]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solver_outcome_reads_back_what_it_prints() {
        for status in STATUSES {
            let outcome = SolverOutcome::Status(status);
            assert_eq!(outcome.to_string(), format!("{status:?}"));
            let json = serde_json::to_string(&outcome).unwrap();
            assert_eq!(json, format!("\"{status:?}\""));
            assert_eq!(serde_json::from_str::<SolverOutcome>(&json).unwrap(), outcome);
        }
        let error = SolverOutcome::Error("Bad input data: P is not upper triangular".into());
        assert_eq!(error.to_string(), "error: Bad input data: P is not upper triangular");
        assert_eq!(error.to_string().parse::<SolverOutcome>().unwrap(), error);
        assert!(SolverOutcome::Status(SolverStatus::Solved).is_solved());
        assert!(!SolverOutcome::Status(SolverStatus::AlmostSolved).is_solved());
        assert!(!error.is_solved());
        assert!("Sloved".parse::<SolverOutcome>().is_err());
        let class = |s: SolverStatus| {
            let o = SolverOutcome::Status(s);
            (o.is_infeasible(), o.stopped_by_deadline(), o.made_insufficient_progress())
        };
        for status in STATUSES {
            let expected = match status {
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => (true, false, false),
                SolverStatus::CallbackTerminated | SolverStatus::MaxTime => (false, true, false),
                SolverStatus::InsufficientProgress => (false, false, true),
                _ => (false, false, false),
            };
            assert_eq!(class(status), expected, "{status:?}");
        }
        assert!(!error.is_infeasible() && !error.stopped_by_deadline() && !error.made_insufficient_progress());
    }

    /// Every seed serializes as the name traces have always held, and reads back.
    #[test]
    fn seed_kinds_read_and_write_their_names() {
        let kinds = [
            (SeedKind::NotChosen, ""),
            (SeedKind::Guide, "guide"),
            (SeedKind::GuideAlt, "guide-alt"),
            (SeedKind::Warm, "warm"),
            (SeedKind::WarmBrake, "warm-brake"),
            (SeedKind::GuideSlow, "guide-slow"),
            (SeedKind::Brake, "brake"),
            (SeedKind::Yield, "yield"),
            (SeedKind::Reverse, "reverse"),
            (SeedKind::RecoveryForward, "recovery-forward"),
            (SeedKind::RecoveryReverse, "recovery-reverse"),
            (SeedKind::RecoveryBrake, "recovery-brake"),
        ];
        for (kind, name) in kinds {
            assert_eq!(kind.name(), name);
            let json = serde_json::to_string(&kind).unwrap();
            assert_eq!(json, format!("\"{name}\""));
            assert_eq!(serde_json::from_str::<SeedKind>(&json).unwrap(), kind);
        }
        assert_eq!(SeedKind::default(), SeedKind::NotChosen);
        assert!(serde_json::from_str::<SeedKind>("\"wram\"").is_err());
        let d = Diagnostics {
            seed: SeedKind::Warm,
            seeds: vec![(SeedKind::Guide, 1.5), (SeedKind::Warm, 0.5)],
            ..Default::default()
        };
        let json = serde_json::to_string(&d).unwrap();
        assert!(json.starts_with(r#"{"seed":"warm","seeds":[["guide",1.5],["warm",0.5]],"#), "{json}");
        assert_eq!(serde_json::from_str::<Diagnostics>(&json).unwrap(), d);
        assert!(serde_json::to_string(&Diagnostics::default()).unwrap().starts_with(r#"{"seed":"","seeds":[],"#));
    }

    #[test]
    fn stalled_reads_and_writes_like_the_other_statuses_and_old_diagnostics_still_read() {
        let s = PlanStatus::Stalled("no progress towards the goal: no descent".into());
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(json, r#"{"status":"Stalled","reason":"no progress towards the goal: no descent"}"#);
        assert_eq!(serde_json::from_str::<PlanStatus>(&json).unwrap(), s);
        assert_eq!(serde_json::from_str::<PlanStatus>(r#"{"status":"Ok"}"#).unwrap(), PlanStatus::Ok);
        let old = r#"{"seed":"warm","seeds":[],"iterations":[],"converged":true,"objective":{"c0":0.0,"c1":0.0,"c2":0.0,"c3":0.0,"speed":0.0,"smoothness":0.0,"total":0.0},"obstacles_in_reach":0,"solve_ms":1.0}"#;
        let d: Diagnostics = serde_json::from_str(old).unwrap();
        assert_eq!((d.progress, d.detour), (Progress::Unknown, false));
        assert_eq!(d.seed, SeedKind::Warm);
        let stalled = Progress::Stalled { cause: super::super::progress::StallCause::NoDescent };
        let json = serde_json::to_string(&stalled).unwrap();
        assert_eq!(json, r#"{"state":"stalled","cause":{"kind":"no_descent"}}"#);
        assert_eq!(serde_json::from_str::<Progress>(&json).unwrap(), stalled);
        let old_warm = r#"{"previous_time_s":0.2,"previous_controls":[[0.1,0.0]],"progress":1.5}"#;
        let w: super::super::WarmState = serde_json::from_str(old_warm).unwrap();
        assert!(w.progress_log.is_empty() && !w.detour);
    }

    /// A solve stopped by its time limit leaves NaN in its record, a plan without obstacles an
    /// infinite clearance; serde_json writes both as `null`, and the trace must read them back
    /// (it did not: `trace export` refused every trace with a deadline-cut iteration).
    #[test]
    fn non_finite_numbers_read_back_as_written() {
        let iteration = MmIteration {
            solver_status: SolverOutcome::Status(SolverStatus::MaxTime),
            solver_iterations: 7,
            accepted: false,
            merit: 1.0,
            objective: 0.5,
            predicted_merit: f64::NAN,
            surrogate_gap: f64::NAN,
            trust_position: 0.3,
            solve_ms: 2.0,
            solver_ms: 1.5,
            size: ProgramSize::default(),
        };
        let json = serde_json::to_string(&iteration).unwrap();
        assert!(json.contains(r#""predicted_merit":null,"surrogate_gap":null"#), "{json}");
        let back: MmIteration = serde_json::from_str(&json).unwrap();
        assert!(back.predicted_merit.is_nan() && back.surrogate_gap.is_nan());
        assert_eq!(serde_json::to_string(&back).unwrap(), json);
        let plan = Plan { clearance: vec![f64::INFINITY, 0.25], ..Plan::default() };
        let back: Plan = serde_json::from_str(&serde_json::to_string(&plan).unwrap()).unwrap();
        assert_eq!(back.clearance, plan.clearance);
    }

    #[test]
    fn breakdown_without_other_terms_serializes_as_before() {
        let old = r#"{"c0":1.0,"c1":-2.0,"c2":0.5,"c3":-0.25,"speed":0.125,"smoothness":0.0,"total":3.0}"#;
        let b: ObjectiveBreakdown = serde_json::from_str(old).unwrap();
        assert_eq!(b.other, 0.0);
        assert_eq!(serde_json::to_string(&b).unwrap(), old);
        let with_other = ObjectiveBreakdown { other: 0.5, ..b };
        let json = serde_json::to_string(&with_other).unwrap();
        assert_eq!(serde_json::from_str::<ObjectiveBreakdown>(&json).unwrap(), with_other);
    }
}
