//! Planner settings with documented defaults, the run-time weights of the cost terms, and
//! Clarabel's settings for the MM subproblems.

use clarabel::solver::DefaultSettings;
use serde::{Deserialize, Serialize};

use super::limits::{self, check_count, check_finite, check_range, LimitError};
use crate::problem::TrustRegion;

/// Weights of the objective's terms. Each term is normalised (see `problem::terms`) so that a
/// weight of 1 is a comparable pull for each.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// alpha0: path tracking, mean squared position error (m^2) per step.
    pub tracking: f64,
    /// Heading error weight inside the tracking term, per rad^2.
    pub heading: f64,
    /// Speed tracking, mean squared speed error ((m/s)^2) per step (RDA's w_u).
    pub speed: f64,
    /// Control smoothness, mean squared change of the controls per step.
    pub smoothness: f64,
    /// alpha1: communication, mean sum-rate (bit/s/Hz) per step, negated.
    pub rate: f64,
    /// alpha2: learning, the models' error after the horizon, scaled to the rate term.
    pub learning: f64,
    /// alpha3: safety, mean safety distance (m) per step, negated.
    pub safety: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self { tracking: 1.0, heading: 0.05, speed: 1.0, smoothness: 0.1, rate: 0.2, learning: 1.0, safety: 1.0 }
    }
}

/// The largest weight accepted anywhere (scenario files, control requests, `--set`): the terms
/// are normalised to order one, so a weight of 1e6 already drowns every other term. Any weights
/// in `[0, MAX_WEIGHT]` give programs the solver can take, because the planner divides the
/// objective by [`Weights::objective_scale`] (a test plans the factory start with every weight,
/// and each one alone, at this bound).
pub const MAX_WEIGHT: f64 = 1e6;

/// Why a weight cannot be set by name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightError {
    /// The name is neither a field of [`Weights`] nor one of `alpha0..alpha3`.
    #[error("unknown weight \"{0}\" (expected alpha0..alpha3 or one of {names})", names = Weights::NAMES.join(", "))]
    Unknown(String),
    /// Weights are finite and in `[0, MAX_WEIGHT]`.
    #[error("weight {name} must be a finite number in [0, {MAX_WEIGHT:e}], got {value}")]
    OutOfRange {
        /// The weight's field name.
        name: &'static str,
        /// The value refused.
        value: f64,
    },
}

impl From<WeightError> for LimitError {
    /// The weight's field as a scenario file spells it (`weights.rate`).
    fn from(e: WeightError) -> Self {
        match e {
            WeightError::OutOfRange { name, .. } => limits::out_of_limits(format!("weights.{name}"), e.to_string()),
            WeightError::Unknown(name) => limits::out_of_limits(format!("weights.{name}"), "unknown weight"),
        }
    }
}

impl Weights {
    /// The field names, in declaration order.
    pub const NAMES: [&'static str; 7] = ["tracking", "heading", "speed", "smoothness", "rate", "learning", "safety"];

    /// The field name a weight is known by: `alpha0..alpha3` are the paper's names of
    /// `tracking`, `rate`, `learning` and `safety`; a field name maps to itself.
    pub fn canonical_name(name: &str) -> Result<&'static str, WeightError> {
        let field = match name {
            "alpha0" => "tracking",
            "alpha1" => "rate",
            "alpha2" => "learning",
            "alpha3" => "safety",
            other => other,
        };
        Self::NAMES.into_iter().find(|n| *n == field).ok_or_else(|| WeightError::Unknown(name.to_string()))
    }

    /// The field called `name` (a field name or `alpha0..alpha3`).
    fn field_mut(&mut self, name: &str) -> Result<(&'static str, &mut f64), WeightError> {
        let field = Self::canonical_name(name)?;
        let slot = match field {
            "tracking" => &mut self.tracking,
            "heading" => &mut self.heading,
            "speed" => &mut self.speed,
            "smoothness" => &mut self.smoothness,
            "rate" => &mut self.rate,
            "learning" => &mut self.learning,
            _ => &mut self.safety,
        };
        Ok((field, slot))
    }

    /// Sets the weight called `name` to `value` (finite, in `[0, MAX_WEIGHT]`).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), WeightError> {
        let (field, slot) = self.field_mut(name)?;
        check_weight(field, value)?;
        *slot = value;
        Ok(())
    }

    /// Checks every weight against the one bound, `[0, MAX_WEIGHT]` and finite; the error names
    /// the first weight outside it.
    pub fn validate(&self) -> Result<(), WeightError> {
        let values = [self.tracking, self.heading, self.speed, self.smoothness, self.rate, self.learning, self.safety];
        Self::NAMES.into_iter().zip(values).try_for_each(|(name, value)| check_weight(name, value))
    }

    /// What the objective is divided by before the planner uses it: `max(1, w)` with `w` the
    /// largest effective weight (the heading weight counts times the tracking weight, which it
    /// is a ratio of).
    ///
    /// Scaling every weight by one factor leaves the best trade-off between the cost terms where
    /// it is, but not the two things the weights are measured against: the exact penalty on
    /// clearance shortfalls (`slack_penalty`, which must exceed the terms' pull for the program
    /// to prefer safety) and Clarabel's absolute tolerances (the program is stamped without
    /// equilibration, so costs must stay of order one). Measured from the factory start (issue
    /// 13, finding 9): one weight at 1e4 gave `Unsafe`, every weight at 20 gave `Unsafe` under
    /// RDA, every weight at 1e6 gave `Infeasible` under every scheme; with the objective divided
    /// by this scale every weight up to [`MAX_WEIGHT`] plans verified. With every weight at
    /// most 1 (the defaults) the scale is 1 and the programs are exactly those of before.
    pub fn objective_scale(&self) -> f64 {
        [
            self.tracking,
            self.tracking * self.heading,
            self.speed,
            self.smoothness,
            self.rate,
            self.learning,
            self.safety,
        ]
        .into_iter()
        .fold(1.0, f64::max)
    }

    /// The weights the planner uses: every weight divided by [`Self::objective_scale`], except
    /// `heading`, a ratio inside the tracking term.
    pub fn scaled(&self) -> Self {
        let k = self.objective_scale();
        Self {
            tracking: self.tracking / k,
            heading: self.heading,
            speed: self.speed / k,
            smoothness: self.smoothness / k,
            rate: self.rate / k,
            learning: self.learning / k,
            safety: self.safety / k,
        }
    }

    /// The weight called `name`.
    pub fn get(&self, name: &str) -> Result<f64, WeightError> {
        let mut copy = *self;
        copy.field_mut(name).map(|(_, v)| *v)
    }
}

fn check_weight(name: &'static str, value: f64) -> Result<(), WeightError> {
    if value.is_finite() && (0.0..=MAX_WEIGHT).contains(&value) {
        Ok(())
    } else {
        Err(WeightError::OutOfRange { name, value })
    }
}

/// The longest deadline a mission may set, milliseconds (one minute): the top of
/// [`limits::DEADLINE_MS`], and what [`Deadline::Off`] budgets a replan with.
pub const MAX_DEADLINE_MS: f64 = limits::DEADLINE_MS.1;

/// How long one replan may take, counted from the call to `Planner::plan`.
///
/// In a scenario file and in a trace's mission, `planner.deadline_ms` is a number of
/// milliseconds ([`Deadline::Millis`]), the word `"off"` ([`Deadline::Off`]), or absent
/// ([`Deadline::HalfStep`]). [`PlannerSettings::set_deadline`] is the one place a deadline is
/// checked, whichever way it comes in (file, control request, command line).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(from = "DeadlineText", into = "DeadlineText")]
pub enum Deadline {
    /// Half of T0 (the default; [`PlannerSettings::deadline`] says why).
    #[default]
    HalfStep,
    /// This many milliseconds, in [`limits::DEADLINE_MS`](super::limits::DEADLINE_MS).
    Millis(f64),
    /// No deadline binds: the simulator in simulated time and trace replay, whose plans must
    /// not depend on the machine's speed. A replan is still budgeted [`MAX_DEADLINE_MS`].
    Off,
}

/// How a [`Deadline`] is written: milliseconds, or the word `"off"` (absent: half of T0).
#[derive(Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
enum DeadlineText {
    /// Milliseconds.
    Millis(f64),
    /// The word `"off"`.
    Word(DeadlineWord),
}

/// The one word a deadline may be.
#[derive(Serialize, Deserialize, schemars::JsonSchema)]
enum DeadlineWord {
    /// No deadline.
    #[serde(rename = "off")]
    Off,
}

impl From<DeadlineText> for Deadline {
    fn from(t: DeadlineText) -> Self {
        match t {
            DeadlineText::Millis(ms) => Deadline::Millis(ms),
            DeadlineText::Word(DeadlineWord::Off) => Deadline::Off,
        }
    }
}

impl From<Deadline> for DeadlineText {
    fn from(d: Deadline) -> Self {
        match d {
            // Never written: the field is skipped when it holds the default.
            Deadline::HalfStep => DeadlineText::Millis(f64::NAN),
            Deadline::Millis(ms) => DeadlineText::Millis(ms),
            Deadline::Off => DeadlineText::Word(DeadlineWord::Off),
        }
    }
}

impl Deadline {
    /// A control request's deadline in microseconds: 0 is the default (half of T0).
    pub fn from_micros(us: u32) -> Self {
        match us {
            0 => Deadline::HalfStep,
            us => Deadline::Millis(f64::from(us) * 1e-3),
        }
    }

    /// Whether this is the default, [`Deadline::HalfStep`].
    pub fn is_half_step(&self) -> bool {
        *self == Deadline::HalfStep
    }

    /// Checks a deadline: milliseconds must be finite and in
    /// [`limits::DEADLINE_MS`](super::limits::DEADLINE_MS).
    pub fn validate(&self) -> Result<(), LimitError> {
        let (lo, hi) = limits::DEADLINE_MS;
        match *self {
            Deadline::Millis(ms) if !(ms.is_finite() && (lo..=hi).contains(&ms)) => Err(limits::out_of_limits(
                "planner.deadline_ms",
                format!("a deadline must be {lo} to {hi} ms, or off (none), or left out (half of T0); got {ms} ms"),
            )),
            _ => Ok(()),
        }
    }
}

/// How the planner solves one replan. Defaults follow the paper's parameters where it has them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerSettings {
    /// Steps in the horizon, H (default 20).
    pub horizon: usize,
    /// Step length T0 in seconds (default 0.2, the paper's).
    pub step_s: f64,
    /// Smallest clearance a plan may have, metres (default 0.1). Verification checks it.
    pub d_min: f64,
    /// Largest safety distance the C3 term rewards, metres (default 0.5).
    pub d_max: f64,
    /// The fixed safety distance of OBCA, metres (default 0.2).
    pub fixed_distance: f64,
    /// PMM+Commu's clearance between the discs, metres (default 0.5, "a large safety margin").
    pub pmm_margin: f64,
    /// Cap on MM iterations in one replan (default 4: warm replans continue where the previous
    /// one stopped, real-time-iteration style).
    pub max_mm_iterations: usize,
    /// Surrogate gap below which MM may stop, bit/s/Hz (default 0.01).
    pub gap_tolerance: f64,
    /// Merit change, relative to `max(1, |merit|)`, below which MM may stop (default 3e-3).
    pub objective_tolerance: f64,
    /// Initial trust-region half-width on positions, metres (default 0.3).
    pub trust_position_m: f64,
    /// Initial trust-region half-width on headings, radians (default 0.2).
    pub trust_heading_rad: f64,
    /// Penalty per metre of safety slack (exact penalty; default 1000).
    pub slack_penalty: f64,
    /// Extra clearance of the coarse guide path beyond the robot's radius and d_max, metres
    /// (default 0.1).
    pub guide_margin: f64,
    /// Extra distance beyond the trust region within which (obstacle, step) pairs are kept,
    /// metres (default 0.3).
    pub prune_margin: f64,
    /// Window of the progress monitor, seconds (default 3): a robot that gains less than
    /// `planner::progress::stall_threshold_m` over it, short of the goal and with no mover near,
    /// gets `Stalled` plans.
    pub stall_window_s: f64,
    /// Longest a robot may wait for a moving obstacle before its plans turn `Stalled`, seconds
    /// (default 30): the progress monitor's `waiting` has an end, so a robot that waits at a
    /// crossing with no gap (or behind a mover that parked) is reported, not left waiting in
    /// silence.
    pub max_wait_s: f64,
    /// Most (obstacle, step) pairs the program holds per step, the nearest (default 8; no
    /// built-in scene comes near it). The rest are left out of the program, not out of the
    /// verification; the diagnostics say how many.
    pub max_pairs_per_step: usize,
    /// Whether a pair whose interval from the step before may dip near the required clearance
    /// also holds that interval in the program (default false): the pair's separating direction
    /// then certifies the step before too, so that the first solve keeps the clearance between
    /// the steps, not only at them (`problem/terms/collision_dual.rs`). Off, a plan that dips
    /// between two steps is repaired after the solve, at up to 3 rounds of 4 MM iterations.
    /// Off by default: on the built-in scenes it removes every repair and the longest replans,
    /// but changes which way the robots go, and not every outcome of the comparison and the
    /// traffic campaign holds with it (docs/replan-speed.md has the runs).
    pub between_step_rows: bool,
    /// Time one replan may take, counted from the call (default: half of T0, see
    /// [`PlannerSettings::deadline`]); set it with [`PlannerSettings::set_deadline`], which
    /// checks it. Written `deadline_ms`: milliseconds, or `"off"`.
    #[serde(rename = "deadline_ms", skip_serializing_if = "Deadline::is_half_step")]
    #[schemars(with = "DeadlineText")]
    pub deadline: Deadline,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            horizon: 20,
            step_s: 0.2,
            d_min: 0.1,
            d_max: 0.5,
            fixed_distance: 0.2,
            pmm_margin: 0.5,
            max_mm_iterations: 4,
            gap_tolerance: 0.01,
            objective_tolerance: 3e-3,
            trust_position_m: 0.3,
            trust_heading_rad: 0.2,
            slack_penalty: 1000.0,
            guide_margin: 0.1,
            prune_margin: 0.3,
            stall_window_s: 3.0,
            max_wait_s: 30.0,
            max_pairs_per_step: 8,
            between_step_rows: false,
            deadline: Deadline::HalfStep,
        }
    }
}

impl PlannerSettings {
    /// The deadline of one replan: `deadline_ms`, or half of T0 when it is not set (100 ms at the
    /// default T0 of 0.2 s).
    ///
    /// Why half of T0: a plan must be in force before the next replan begins, one period later;
    /// half the period leaves the other half for the robot's own controller, the transport and
    /// a late state, and absorbs one overrun without skipping a period. On this machine the
    /// closed-loop replans on the built-in scenes stay well inside it, so the default changes no
    /// plan there; it bites on pathological input (very many obstacles near the robot).
    pub fn deadline(&self) -> std::time::Duration {
        let ms = match self.deadline {
            Deadline::HalfStep => self.step_s * 1e3 / 2.0,
            Deadline::Millis(ms) => ms,
            Deadline::Off => MAX_DEADLINE_MS,
        };
        // Validated settings never need the clamp; a NaN or a negative number stops at once.
        std::time::Duration::try_from_secs_f64((ms * 1e-3).clamp(0.0, 3600.0)).unwrap_or_default()
    }

    /// Sets the deadline after checking it ([`Deadline::validate`]); nothing changes when it is
    /// refused.
    pub fn set_deadline(&mut self, deadline: Deadline) -> Result<(), LimitError> {
        deadline.validate()?;
        self.deadline = deadline;
        Ok(())
    }

    /// Checks every setting against its range in [`limits`] and against the others (`d_max >=
    /// d_min`, the stall window at least one step); the error names the first field outside,
    /// as a scenario file spells it (`planner.horizon`).
    pub fn validate(&self) -> Result<(), LimitError> {
        check_count("planner.horizon", self.horizon, limits::HORIZON)?;
        check_range("planner.step_s", self.step_s, limits::STEP_S)?;
        check_range("planner.d_min", self.d_min, (0.0, limits::DISTANCE))?;
        for (field, v) in [("planner.d_max", self.d_max), ("planner.fixed_distance", self.fixed_distance)] {
            check_finite(field, &[v])?;
            if v < self.d_min {
                return Err(limits::out_of_limits(field, format!("must be >= d_min ({})", self.d_min)));
            }
            check_range(field, v, (0.0, limits::DISTANCE))?;
        }
        check_range("planner.pmm_margin", self.pmm_margin, (0.0, limits::DISTANCE))?;
        check_count("planner.max_mm_iterations", self.max_mm_iterations, (1, limits::MM_ITERATIONS))?;
        for (field, v, range) in [
            ("planner.gap_tolerance", self.gap_tolerance, limits::TOLERANCE),
            ("planner.objective_tolerance", self.objective_tolerance, limits::TOLERANCE),
            ("planner.trust_position_m", self.trust_position_m, limits::TRUST_POSITION_M),
            ("planner.trust_heading_rad", self.trust_heading_rad, limits::TRUST_HEADING_RAD),
            ("planner.slack_penalty", self.slack_penalty, limits::SLACK_PENALTY),
            ("planner.guide_margin", self.guide_margin, (0.0, limits::DISTANCE)),
            ("planner.prune_margin", self.prune_margin, (0.0, limits::DISTANCE)),
        ] {
            check_range(field, v, range)?;
        }
        check_count("planner.max_pairs_per_step", self.max_pairs_per_step, (1, limits::PAIRS_PER_STEP))?;
        self.deadline.validate()?;
        check_range("planner.stall_window_s", self.stall_window_s, limits::STALL_WINDOW_S)?;
        check_range("planner.max_wait_s", self.max_wait_s, limits::STALL_WINDOW_S)?;
        if self.stall_window_s < self.step_s {
            return Err(limits::out_of_limits(
                "planner.stall_window_s",
                format!("must be >= step_s ({})", self.step_s),
            ));
        }
        Ok(())
    }

    /// The trust region every replan starts MM with.
    pub(crate) fn initial_trust(&self) -> TrustRegion {
        TrustRegion { position: self.trust_position_m, heading: self.trust_heading_rad }
    }
}

/// Clarabel's gap and feasibility tolerances. 1e-5, not 1e-6: on the factory closed loop
/// (three rounds alternated with 1e-6, docs/solver-settings.md) the same replans and MM
/// iterations, the comparison's outcomes unchanged, and replans 9 % faster at the median and
/// 12-35 % at p99. 1e-4 was faster per solve but took more MM iterations and a longer tail.
/// The programs are in metres and costs of order one, so 1e-5 is 10 microns of row violation,
/// far inside the 1 cm verification margin the collision rows keep.
const TOLERANCE: f64 = 1e-5;

/// Clarabel's settings for the MM subproblems, at the given step fraction (0.99 first, 0.9 for
/// the retry of a stalled solve).
///
/// Ruiz equilibration and iterative refinement are off: on the programs of this family they
/// cost solver time and retries without changing a status (docs/solver-settings.md has the
/// measurements; `cldnav bench solver-settings` re-solves dumped programs under variants).
/// Without equilibration the tolerances apply to the program as stamped, which the terms keep in
/// metres, radians and normalised costs of order one.
///
/// No time limit: the deadline stops a solve at an instant that covers its setup too
/// (`ProgramBuilder::solve_until`, `planner::deadline`).
pub(crate) fn clarabel_settings(max_step_fraction: f64) -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        max_step_fraction,
        max_iter: 100,
        tol_gap_abs: TOLERANCE,
        tol_gap_rel: TOLERANCE,
        tol_feas: TOLERANCE,
        equilibrate_enable: false,
        iterative_refinement_enable: false,
        ..DefaultSettings::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_by_name() {
        let mut w = Weights::default();
        w.set("alpha2", 5.0).unwrap();
        assert_eq!(w.learning, 5.0);
        w.set("smoothness", 0.5).unwrap();
        assert_eq!(w.get("smoothness").unwrap(), 0.5);
        assert_eq!(w.get("alpha0").unwrap(), w.tracking);
        assert_eq!(Weights::canonical_name("alpha3").unwrap(), "safety");
        assert!(matches!(w.set("alpha4", 1.0), Err(WeightError::Unknown(_))));
        assert!(matches!(w.set("rate", -1.0), Err(WeightError::OutOfRange { name: "rate", .. })));
        assert!(matches!(w.set("rate", f64::NAN), Err(WeightError::OutOfRange { .. })));
    }

    #[test]
    fn a_deadline_is_milliseconds_off_or_left_out() {
        let parse = |text: &str| toml::from_str::<PlannerSettings>(text).map(|p| p.deadline);
        assert_eq!(parse("deadline_ms = 10").unwrap(), Deadline::Millis(10.0));
        assert_eq!(parse("deadline_ms = 2.5").unwrap(), Deadline::Millis(2.5));
        assert_eq!(parse("deadline_ms = \"off\"").unwrap(), Deadline::Off);
        assert_eq!(parse("").unwrap(), Deadline::HalfStep);
        assert!(parse("deadline_ms = \"none\"").is_err(), "one word only");
        for (d, json) in
            [(Deadline::Off, Some("\"off\"")), (Deadline::Millis(10.0), Some("10.0")), (Deadline::HalfStep, None)]
        {
            let settings = PlannerSettings { deadline: d, ..PlannerSettings::default() };
            let text = serde_json::to_string(&settings).unwrap();
            match json {
                Some(j) => assert!(text.contains(&format!("\"deadline_ms\":{j}")), "{text}"),
                None => assert!(!text.contains("deadline_ms"), "{text}"),
            }
            assert_eq!(serde_json::from_str::<PlannerSettings>(&text).unwrap().deadline, d);
        }
    }

    #[test]
    fn every_deadline_is_checked_in_one_place() {
        let mut s = PlannerSettings::default();
        assert_eq!(s.deadline(), std::time::Duration::from_millis(100), "half of T0");
        s.set_deadline(Deadline::Millis(10.0)).unwrap();
        assert_eq!(s.deadline(), std::time::Duration::from_millis(10));
        for ms in [0.0, 0.09, -1.0, f64::NAN, f64::INFINITY, 60_000.5] {
            let e = s.set_deadline(Deadline::Millis(ms)).unwrap_err();
            assert_eq!(e.field, "planner.deadline_ms");
            assert!(e.message.contains("0.1 to 60000 ms"), "{e}");
            assert_eq!(s.deadline, Deadline::Millis(10.0), "nothing applied");
        }
        s.set_deadline(Deadline::Off).unwrap();
        assert_eq!(s.deadline(), std::time::Duration::from_secs(60));
        assert_eq!(Deadline::from_micros(0), Deadline::HalfStep);
        assert_eq!(Deadline::from_micros(2500), Deadline::Millis(2.5));
    }

    #[test]
    fn the_default_weights_are_used_as_they_are() {
        let w = Weights::default();
        assert_eq!(w.objective_scale(), 1.0);
        assert_eq!(w.scaled(), w);
        let mut big = w;
        big.set("tracking", 100.0).unwrap();
        big.set("heading", 4.0).unwrap();
        assert_eq!(big.objective_scale(), 400.0);
        let s = big.scaled();
        assert_eq!((s.tracking, s.heading, s.safety), (0.25, 4.0, 1.0 / 400.0));
    }
}
