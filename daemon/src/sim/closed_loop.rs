//! One mission in closed loop: at each step the planner solves from the current state, the
//! first control is applied to the exact robot model for T0, the true channel (the scenario's
//! `truth_sensors`: the planner's model unless the scenario's `[truth]` overrides it) is
//! integrated into the data ledger, and collisions are checked exactly with parry.
//!
//! The obstacles are where the world's scripts put them at each step's time; the planner gets
//! them there with the motion perception reports (current velocity, noise if the scenario sets
//! it), or, with [`RunLimits::prediction`] off, as static obstacles at their current poses. The
//! collision check is continuous over each step against the moving shapes (`continuous.rs`).
//!
//! The run ends at the goal (within the scenario's tolerance), at a collision (exact clearance
//! <= 0 at a pose or anywhere between two), when the simulator's own deadlock test fires (less
//! than `deadlock_progress_m` of progress along the reference in `deadlock_window_s`, while the
//! robot drove less than `deadlock_motion_m`), at the step cap, or when the planner refuses its
//! input. The motion condition keeps a detour from counting as a deadlock: round a block across
//! the reference a robot drives away from the reference and from the goal for longer than the
//! window (issue 11's narrow gap). A robot that drives for ever without arriving ends at the
//! step cap instead, which is reported as such. A deadlock the planner reported (a
//! `Stalled` plan within the deadlock window) ends the run as `stalled`; one only the simulator
//! noticed as `deadlock`: the planner stood still in silence. A robot whose newest plan says it
//! is `waiting` for a mover is not deadlocked: the world runs on, and a wait longer than the
//! planner's `max_wait_s` ends as a reported stall. Nor is one whose planner closed a passage to
//! its guide within the window (`planner::blocked_passages`): it is trying another route, and
//! has a bounded number of them.

use serde::Serialize;

use super::lidar::{LidarReport, LidarSensing};
use super::world::{deepest_contact, Approach, World};
use crate::model::kinematics::{position, Control, State};
use crate::model::learning::DataLedger;
use crate::planner::progress::ProgressKind;
use crate::planner::reference::Polyline;
use crate::planner::settings::Deadline;
use crate::planner::{PlanOutcome, PlanStatus, Planner, RobotState, Snapshot, StatusKind, WarmStart};
use crate::scenario::Scenario;
use crate::trace::{ConfigRecord, SolveEvent, SolveRecord, TraceWriter};

/// Limits of a closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunLimits {
    /// Step cap (default 600: two minutes at T0 = 0.2 s).
    pub max_steps: usize,
    /// Window for deadlock detection, seconds (default 6).
    pub deadlock_window_s: f64,
    /// Progress along the reference below which the window counts as a deadlock (default 0.1 m).
    pub deadlock_progress_m: f64,
    /// Distance driven over the window (path length) from which the robot is not deadlocked
    /// whatever its progress (default 1.5 m: a quarter of the window at 0.25 m/s, a third of
    /// what the built-in robot's nominal speed covers; issue 11's creeping car, under 0.13 m/s,
    /// stays a deadlock).
    pub deadlock_motion_m: f64,
    /// Whether replans keep the mission's wall-clock deadline (default false). The simulator
    /// runs in simulated time: without a deadline its runs are the same on every machine and
    /// under any load, which the comparison needs; with it, a run shows what the deadline does
    /// to the plans on this machine, as the daemon would.
    pub wall_clock_deadline: bool,
    /// Whether the planner is told how the obstacles move (default true); off, it gets every
    /// obstacle as static at its current pose while the world still moves them
    /// (`--no-prediction`).
    pub prediction: bool,
    /// Where the planner's obstacles come from (default the truth; `--perception lidar`).
    pub sensing: Sensing,
}

/// Where the planner's obstacles come from in closed loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Sensing {
    /// Every obstacle's true shape, and the movers' reported motions.
    #[default]
    Truth,
    /// What the perception crate makes of the scans of the scenario's simulated lidar
    /// (`[robot.lidar]`, `sim/lidar.rs`), with the scenario's static obstacles as the robot's
    /// known map when `mapped` (the planner then gets the map too).
    Lidar {
        /// Whether the robot knows the static obstacles (`--perception lidar`) or sees only
        /// the scan (`--perception lidar-unmapped`).
        mapped: bool,
    },
}

impl Default for RunLimits {
    fn default() -> Self {
        Self {
            max_steps: 600,
            deadlock_window_s: 6.0,
            deadlock_progress_m: 0.1,
            deadlock_motion_m: 1.5,
            wall_clock_deadline: false,
            prediction: true,
            sensing: Sensing::Truth,
        }
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// Within the goal tolerance.
    Goal,
    /// The exact footprint touched an obstacle.
    Collision,
    /// No progress along the reference for the deadlock window, and the planner said nothing
    /// (no `Stalled` plan, no plan whose progress state is stalled, in that window).
    Deadlock,
    /// No progress along the reference for the deadlock window, reported by the planner: a
    /// `Stalled` plan, or an `Unsafe`/`Infeasible` one whose progress state is stalled, within
    /// that window.
    Stalled,
    /// The step cap was reached.
    StepCap,
    /// The planner refused the input (`PlanStatus::BadInput`).
    BadInput,
}

/// One simulated step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepRecord {
    /// State before the step.
    pub state: State,
    /// Control applied for the step.
    pub control: Control,
    /// The plan's status.
    pub status: StatusKind,
    /// Replan wall time, ms.
    pub solve_ms: f64,
    /// MM iterations of the replan.
    pub mm_iterations: usize,
    /// Exact clearance of the state after the step to the nearest obstacle, metres.
    pub clearance: f64,
    /// The progress monitor's state at the replan.
    pub progress: ProgressKind,
    /// Passages the planner has closed to its guide so far (`planner::blocked_passages`).
    pub blocked_passages: usize,
    /// Simulated time at the start of the step, seconds.
    pub time_s: f64,
    /// Closest approach to a static obstacle over the step (continuous check).
    pub closest_static: Option<Approach>,
    /// Closest approach to a moving obstacle over the step (continuous check).
    pub closest_moving: Option<Approach>,
}

impl StepRecord {
    /// The deepest contact of the step: at the end pose or between the poses.
    pub fn contact(&self) -> Option<Approach> {
        deepest_contact(self.closest_static, self.closest_moving)
    }

    /// Whether the robot touched an obstacle during the step.
    pub fn collided(&self) -> bool {
        self.clearance <= 0.0 || self.contact().is_some()
    }
}

/// A finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Every step.
    pub steps: Vec<StepRecord>,
    /// The final state.
    pub final_state: State,
    /// Data collected.
    pub ledger: DataLedger,
    /// Why it ended.
    pub end: EndReason,
    /// Whether the planner was told how the obstacles move ([`RunLimits::prediction`]).
    pub prediction: bool,
    /// What the lidar's scans came to (lidar runs only).
    pub lidar: Option<LidarReport>,
}

/// Runs the scenario's mission in closed loop; `observe` is called after every step with its
/// record, the replan's outcome and the distance left to the goal.
pub fn run(scenario: &Scenario, limits: &RunLimits, observe: impl FnMut(&StepRecord, &PlanOutcome, f64)) -> Run {
    run_traced(scenario, limits, None, observe)
}

/// [`run`], recording every replan into `trace` (one configuration record, then one solve
/// record per step, stamped with the simulated time).
pub fn run_traced(
    scenario: &Scenario,
    limits: &RunLimits,
    trace: Option<&TraceWriter>,
    mut observe: impl FnMut(&StepRecord, &PlanOutcome, f64),
) -> Run {
    let mut mission = scenario.mission.clone();
    if !limits.wall_clock_deadline {
        mission.settings.deadline = Deadline::Off;
    }
    let m = &mission;
    let dt = m.settings.step_s;
    let mut planner = Planner::new();
    let mut warm = WarmStart::default();
    let world = World::new(scenario);
    let mut ledger = world.empty_ledger();
    let mut state = scenario.start;
    let mut state_before = state;
    let mut control: Control = [0.0, 0.0];
    let mut deadlock = DeadlockMonitor::new(&m.reference, limits, dt);
    let mut steps = Vec::new();
    let mut end = EndReason::StepCap;
    let mut lidar = match limits.sensing {
        Sensing::Truth => None,
        Sensing::Lidar { mapped } => match LidarSensing::new(scenario, mapped) {
            Ok(l) => Some(l),
            // A lidar the perception front refuses plans nothing: the run ends at once.
            Err(_) => {
                return Run {
                    steps,
                    final_state: state,
                    ledger,
                    end: EndReason::BadInput,
                    prediction: limits.prediction,
                    lidar: None,
                }
            }
        },
    };
    for i in 0..limits.max_steps {
        if world.at_goal(&state) {
            end = EndReason::Goal;
            break;
        }
        let t = i as f64 * dt;
        let (obstacles, mut motions, seen_at) = match lidar.as_mut() {
            Some(l) => {
                l.scan_through_step(&world, t, state_before, control, dt);
                l.obstacles(t)
            }
            None => (world.obstacles_at(t), world.reported_motions(t), t),
        };
        if !limits.prediction {
            motions.clear();
        }
        let snapshot = Snapshot::new(RobotState { pose: state, control, time_s: t }, &obstacles, m, &ledger)
            .with_motions(&motions, seen_at);
        let warm_before = trace.map(|_| warm.state());
        let outcome = planner.plan(&snapshot, &mut warm);
        if let (Some(t), Some(warm)) = (trace, warm_before) {
            if i == 0 {
                t.config(ConfigRecord { version: 1, mission: m.clone() });
            }
            let solve = SolveEvent {
                state: Some(snapshot.state),
                obstacles: &obstacles,
                motions: snapshot.motions,
                obstacles_time_s: snapshot.obstacles_time_s,
                mission: m,
                config_version: 1,
                ledger: &ledger,
                warm,
                outcome: &outcome,
                plan_sequence: i as u64 + 1,
                state_sequence: i as u64 + 1,
            };
            t.solve(SolveRecord::new(&solve, (snapshot.state.time_s * 1e9) as u64));
        }
        if let PlanStatus::BadInput(_) = outcome.status {
            end = EndReason::BadInput;
            break;
        }
        // Every plan has at least one control (the horizon is at least 1); none would stop.
        control = outcome.plan.controls.first().copied().unwrap_or([0.0, 0.0]);
        let next = world.step(&mut ledger, &state, control, t, dt);
        let record = StepRecord {
            state,
            control,
            status: outcome.status.kind(),
            solve_ms: outcome.diagnostics.solve_ms,
            mm_iterations: outcome.diagnostics.iterations.len(),
            clearance: next.clearance,
            progress: outcome.diagnostics.progress.kind(),
            blocked_passages: outcome.diagnostics.blocked_passages,
            time_s: t,
            closest_static: next.closest_static,
            closest_moving: next.closest_moving,
        };
        observe(&record, &outcome, world.distance_to_goal(&next.state));
        steps.push(record);
        state_before = state;
        state = next.state;
        if next.collided() {
            end = EndReason::Collision;
            break;
        }
        // A robot whose planner says it waits for a mover is not deadlocked: the world runs on (a
        // stopped run would hide a contact a second later) until the wait ends or the planner's
        // wait cap (`planner.max_wait_s`) turns it into a reported stall.
        let waiting = steps.last().is_some_and(|s: &StepRecord| s.progress == ProgressKind::Waiting);
        // Nor is one whose planner closed a passage within the window and tries another route.
        let recent = steps.len().saturating_sub(deadlock.window);
        let rerouting =
            steps.get(recent).zip(steps.last()).is_some_and(|(a, b)| b.blocked_passages > a.blocked_passages);
        if deadlock.stalled(&state) && !waiting && !rerouting {
            // Reported: a `Stalled` plan, or a worse status (`Unsafe`, `Infeasible`) whose progress
            // byte says stalled: either way the robot stack was told.
            let reported =
                steps[recent..].iter().any(|s| s.status == StatusKind::Stalled || s.progress == ProgressKind::Stalled);
            end = if reported { EndReason::Stalled } else { EndReason::Deadlock };
            break;
        }
    }
    if end == EndReason::StepCap && world.at_goal(&state) {
        end = EndReason::Goal;
    }
    let lidar = lidar.map(|l| l.report());
    Run { steps, final_state: state, ledger, end, prediction: limits.prediction, lidar }
}

/// Progress along the reference over the run, for the deadlock end: the robot's projection onto
/// the reference after every step (searched from half a metre behind the previous one), and the
/// distance it has driven.
struct DeadlockMonitor {
    reference: Polyline,
    window: usize,
    min_progress_m: f64,
    min_motion_m: f64,
    /// Per step: (progress along the reference, path length driven since the start).
    log: Vec<(f64, f64)>,
    last: Option<crate::model::geometry::Vec2>,
}

impl DeadlockMonitor {
    fn new(reference: &[crate::model::geometry::Vec2], limits: &RunLimits, dt: f64) -> Self {
        Self {
            reference: Polyline::new(reference),
            window: (limits.deadlock_window_s / dt).ceil() as usize,
            min_progress_m: limits.deadlock_progress_m,
            min_motion_m: limits.deadlock_motion_m,
            log: Vec::new(),
            last: None,
        }
    }

    /// Records the state's progress; true when the last `window` steps gained less than
    /// `min_progress_m` along the reference and drove less than `min_motion_m`.
    fn stalled(&mut self, state: &State) -> bool {
        let p = position(state);
        let (s_prev, driven_prev) = self.log.last().copied().unwrap_or((0.0, 0.0));
        let driven = driven_prev + self.last.map_or(0.0, |q| (p - q).norm());
        self.last = Some(p);
        let now = self.reference.project(p, s_prev - 0.5);
        self.log.push((now, driven));
        match self.log.len().checked_sub(1 + self.window).and_then(|then| self.log.get(then)) {
            Some(&(s_then, driven_then)) => {
                now - s_then < self.min_progress_m && driven - driven_then < self.min_motion_m
            }
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Vec2;

    /// Along a straight reference: standing still is a deadlock after the window; driving across
    /// the reference (a detour, no progress along it) is not.
    #[test]
    fn a_detour_across_the_reference_is_not_a_deadlock() {
        let reference = [Vec2::new(0.0, 0.0), Vec2::new(20.0, 0.0)];
        let limits = RunLimits::default();
        let dt = 0.2;
        let (mut still, mut across) =
            (DeadlockMonitor::new(&reference, &limits, dt), DeadlockMonitor::new(&reference, &limits, dt));
        let window = (limits.deadlock_window_s / dt).ceil() as usize;
        for k in 0..=window + 2 {
            let y = 0.8 * k as f64 * dt;
            let (s, a) = (still.stalled(&[2.0, 0.0, 0.0]), across.stalled(&[2.0, y, 1.57]));
            assert_eq!(s, k >= window, "standing still, step {k}");
            assert!(!a, "driving across, step {k}");
        }
    }
}
