//! What one closed-loop run amounts to: the numbers of the paper's comparison, computed from the
//! run's log.
//!
//! - path length `L = sum_i ||p_{i+1} - p_i||` over the driven positions (start, after every
//!   step);
//! - tracking RMSE `sqrt((1/n) sum_i dist(p_i, reference)^2)` over the positions after every
//!   step, `dist` the distance to the reference polyline (not to a time-indexed point: a scheme
//!   that drives slowly on the line is not charged for it);
//! - classification error of model e: `Psi_e(A_e + collected_e) = a_e (A_e + collected_e)^(-b_e)`;
//! - solve time percentiles by nearest rank over the run's replans;
//! - the time from standstill to the first `Stalled` plan: from the first step after which the
//!   robot never again got [`stall_threshold_m`] further along the reference or closer to the
//!   goal than it was at that first report, nor drove that far (path length), to the report
//!   (`Stillness`).
//! - collisions (which obstacle, static or moving, when), the smallest clearance to static and
//!   to moving obstacles over the whole run (continuous check, between the poses too), and the
//!   time spent waiting: steps whose applied speed is below [`WAITING_SPEED`], times T0.

use std::collections::BTreeMap;

use serde::Serialize;

use super::closed_loop::{EndReason, Run, StepRecord};
use super::lidar::LidarReport;
use super::world::Approach;
use crate::model::kinematics::{position, State};
use crate::planner::progress::{stall_threshold_m, ProgressKind};
use crate::planner::reference::Polyline;
use crate::planner::scheme::Scheme;
use crate::planner::StatusKind;
use crate::scenario::Scenario;
use crate::stats::Percentiles;

/// Below this applied speed a step counts as waiting, m/s.
pub const WAITING_SPEED: f64 = 0.05;

/// A contact the continuous check found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CollisionEvent {
    /// The obstacle's name.
    pub obstacle: String,
    /// Whether the obstacle moves.
    pub moving: bool,
    /// Simulated time of the contact, seconds.
    pub time_s: f64,
    /// Signed distance there, metres (minus the penetration depth).
    pub distance_m: f64,
}

/// The closest approach of a run to one kind of obstacle (static or moving).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosestApproach {
    /// The obstacle's name.
    pub obstacle: String,
    /// Smallest exact distance over the run, metres (continuous check).
    pub distance_m: f64,
    /// Simulated time at which it happened, seconds.
    pub time_s: f64,
}

/// The numbers of one closed-loop run of one scheme.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// The scheme's command-line name.
    pub scheme: String,
    /// Whether the run ended at the goal.
    pub reached_goal: bool,
    /// Why the run ended.
    pub end_reason: EndReason,
    /// Steps driven.
    pub steps: usize,
    /// Mission time, seconds (`steps T0`).
    pub time_s: f64,
    /// Steps in which the footprint touched an obstacle, at the pose after the step or between
    /// the poses (the run stops at the first).
    pub collisions: usize,
    /// Smallest exact clearance over the run at the poses after each step, metres.
    pub min_clearance_m: f64,
    /// The contacts found (at a pose or between two; the run stops at the first).
    pub collision_events: Vec<CollisionEvent>,
    /// Smallest exact clearance to a static obstacle over the run, between the poses too,
    /// metres (`null` without static obstacles).
    pub min_clearance_static_m: f64,
    /// Smallest exact clearance to a moving obstacle over the run, between the poses too,
    /// metres (`null` without movers).
    pub min_clearance_moving_m: f64,
    /// Where the run came closest to a mover (`null` without movers).
    pub closest_mover: Option<ClosestApproach>,
    /// Time spent waiting: steps whose applied speed was below [`WAITING_SPEED`], times T0.
    pub waiting_time_s: f64,
    /// Whether the planner was told how the obstacles move (false: `--no-prediction`).
    pub prediction: bool,
    /// Length of the driven path, metres.
    pub path_length_m: f64,
    /// Root-mean-square distance of the driven positions to the reference path, metres.
    pub tracking_rmse_m: f64,
    /// Bits received per sensor (by sensor name).
    pub data_bits: BTreeMap<String, f64>,
    /// Bits received from all sensors.
    pub total_bits: f64,
    /// Time spent out of each sensor's line of sight (in a non-LoS region of the simulated
    /// world), seconds: steps whose end pose is in such a region, times T0.
    pub nlos_time_s: BTreeMap<String, f64>,
    /// Samples collected per model (by model name).
    pub samples: BTreeMap<String, f64>,
    /// Classification error per model after the mission, `Psi_e(A_e + collected_e)`.
    pub classification_error: BTreeMap<String, f64>,
    /// Replan wall time, milliseconds.
    pub solve_ms: Percentiles,
    /// How many replans ended with each plan status.
    pub statuses: BTreeMap<String, usize>,
    /// Replans that reported `Stalled`.
    pub stalled_plans: usize,
    /// Seconds from the standstill to the first `Stalled` plan (none without one).
    pub stall_report_delay_s: Option<f64>,
    /// What the lidar's scans came to, with each mover's velocity estimate error (lidar runs
    /// only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lidar: Option<LidarReport>,
}

/// The closest approach of the run picked by `pick` from each step.
fn closest(run: &Run, pick: impl Fn(&StepRecord) -> Option<Approach>) -> Option<Approach> {
    run.steps.iter().filter_map(pick).min_by(|a, b| a.distance.total_cmp(&b.distance))
}

fn name(scenario: &Scenario, i: usize) -> String {
    scenario.obstacle_names.get(i).cloned().unwrap_or_else(|| format!("obstacle{i}"))
}

/// Every step's contact (the continuous check's deepest; a contact at the end pose alone, which
/// the check's end point always sees, is among them).
fn collision_events(scenario: &Scenario, run: &Run) -> Vec<CollisionEvent> {
    run.steps
        .iter()
        .filter_map(StepRecord::contact)
        .map(|a| CollisionEvent {
            obstacle: name(scenario, a.obstacle),
            moving: scenario.movers.get(a.obstacle).is_some_and(Option::is_some),
            time_s: a.time_s,
            distance_m: a.distance,
        })
        .collect()
}

/// The driven positions' states: the start, then the state after every step.
pub fn trajectory(run: &Run) -> Vec<State> {
    let mut states: Vec<State> = run.steps.iter().map(|s| s.state).collect();
    states.push(run.final_state);
    states
}

impl RunSummary {
    /// Summarises `run`, a run of `scheme` on `scenario`.
    pub fn of(scenario: &Scenario, scheme: Scheme, run: &Run) -> Self {
        let m = &scenario.mission;
        let states = trajectory(run);
        let path_length_m = states.windows(2).map(|w| (position(&w[1]) - position(&w[0])).norm()).sum();
        let reference = Polyline::new(&m.reference);
        let driven = &states[1..];
        let tracking_rmse_m = if driven.is_empty() {
            0.0
        } else {
            (driven.iter().map(|s| reference.distance(position(s)).powi(2)).sum::<f64>() / driven.len() as f64).sqrt()
        };
        let data_bits: BTreeMap<String, f64> =
            m.sensors.iter().zip(&run.ledger.bits_per_sensor).map(|(s, b)| (s.name.clone(), *b)).collect();
        let samples = m.models.iter().zip(&run.ledger.samples_per_model).map(|(e, n)| (e.name.clone(), *n)).collect();
        let classification_error = m
            .models
            .iter()
            .zip(&run.ledger.samples_per_model)
            .map(|(e, n)| (e.name.clone(), e.error(e.historical_samples + n)))
            .collect();
        let nlos_time_s = scenario
            .truth_sensors
            .iter()
            .map(|k| {
                let steps = driven.iter().filter(|s| !k.los_at(position(s))).count();
                (k.name.clone(), steps as f64 * m.settings.step_s)
            })
            .collect();
        let solve: Vec<f64> = run.steps.iter().map(|s| s.solve_ms).collect();
        let statuses = run.steps.iter().fold(BTreeMap::new(), |mut acc, s| {
            *acc.entry(s.status.name().to_string()).or_insert(0) += 1;
            acc
        });
        Self {
            scheme: scheme.name().to_string(),
            reached_goal: run.end == EndReason::Goal,
            end_reason: run.end,
            steps: run.steps.len(),
            time_s: run.steps.len() as f64 * m.settings.step_s,
            collisions: run.steps.iter().filter(|s| s.collided()).count(),
            min_clearance_m: run.steps.iter().map(|s| s.clearance).fold(f64::INFINITY, f64::min),
            collision_events: collision_events(scenario, run),
            min_clearance_static_m: closest(run, |s| s.closest_static).map_or(f64::INFINITY, |a| a.distance),
            min_clearance_moving_m: closest(run, |s| s.closest_moving).map_or(f64::INFINITY, |a| a.distance),
            closest_mover: closest(run, |s| s.closest_moving).map(|a| ClosestApproach {
                obstacle: name(scenario, a.obstacle),
                distance_m: a.distance,
                time_s: a.time_s,
            }),
            prediction: run.prediction,
            waiting_time_s: run.steps.iter().filter(|s| s.control[0].abs() < WAITING_SPEED).count() as f64
                * m.settings.step_s,
            path_length_m,
            tracking_rmse_m,
            total_bits: data_bits.values().sum(),
            data_bits,
            nlos_time_s,
            samples,
            classification_error,
            solve_ms: Percentiles::of(&solve),
            statuses,
            stalled_plans: run.steps.iter().filter(|s| s.status == StatusKind::Stalled).count(),
            stall_report_delay_s: stall_report_delay(scenario, run),
            lidar: run.lidar.clone(),
        }
    }
}

/// Seconds from the standstill that ended in the first `Stalled` plan to that plan (see the
/// module documentation); `None` without a `Stalled` plan.
pub fn stall_report_delay(scenario: &Scenario, run: &Run) -> Option<f64> {
    let first = run.steps.iter().position(|s| s.status == StatusKind::Stalled)?;
    let still = Stillness::of(scenario, &run.steps[..=first]);
    Some((first - still.since(first)) as f64 * scenario.mission.settings.step_s)
}

/// The first step at which the robot had stood still (see `Stillness`) for longer than the
/// stall window plus one step, short of the goal, while no plan since the standstill began said
/// `stalled` or `waiting`; with how long it had stood. `None` for a run that never stood still
/// in silence.
pub fn silent_standstill(scenario: &Scenario, run: &Run) -> Option<(usize, f64)> {
    let m = &scenario.mission;
    let still = Stillness::of(scenario, &run.steps);
    let dt = m.settings.step_s;
    for k in 0..run.steps.len() {
        let since = still.since(k);
        let stood = (k - since) as f64 * dt;
        let reported = run.steps[since..=k].iter().any(|s| {
            s.status == StatusKind::Stalled || matches!(s.progress, ProgressKind::Stalled | ProgressKind::Waiting)
        });
        if stood > m.settings.stall_window_s + dt + 1e-9 && !reported && still.to_goal[k] > m.goal_tolerance {
            return Some((k, stood));
        }
    }
    None
}

/// Whether the robot stood still, step by step, as the simulator sees it: from step `j` to `k`
/// it *moved* when it gained the monitor's threshold along the reference or towards the goal,
/// or drove that far (path length: a detour round a block leaves both the reference and the goal
/// behind for a while, and the simulator does not know the planner's route). A robot that moves
/// without getting anywhere is not standing still; the simulator's deadlock test (less than
/// 1.5 m driven in 6 s) or the step cap ends it, and the regression tests require a report
/// then.
struct Stillness {
    along: Vec<f64>,
    to_goal: Vec<f64>,
    driven: Vec<f64>,
    threshold: f64,
}

impl Stillness {
    fn of(scenario: &Scenario, steps: &[StepRecord]) -> Self {
        let m = &scenario.mission;
        let reference = Polyline::new(&m.reference);
        let (mut along, mut driven) = (Vec::with_capacity(steps.len()), Vec::with_capacity(steps.len()));
        for (k, s) in steps.iter().enumerate() {
            let before = along.last().copied().unwrap_or(0.0) - 0.5;
            along.push(reference.project(position(&s.state), before));
            let leg = k
                .checked_sub(1)
                .and_then(|j| steps.get(j))
                .map_or(0.0, |p| (position(&s.state) - position(&p.state)).norm());
            driven.push(driven.last().copied().unwrap_or(0.0) + leg);
        }
        Self {
            along,
            to_goal: steps.iter().map(|s| (position(&s.state) - m.goal()).norm()).collect(),
            driven,
            threshold: stall_threshold_m(m),
        }
    }

    /// The first step of the standstill that `k` is in (`k` itself when it just moved).
    fn since(&self, k: usize) -> usize {
        let moved = |j: usize| {
            self.along[k] - self.along[j] >= self.threshold
                || self.to_goal[j] - self.to_goal[k] >= self.threshold
                || self.driven[k] - self.driven[j] >= self.threshold
        };
        (0..k).rev().find(|&j| moved(j)).map_or(0, |j| j + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::closed_loop::StepRecord;

    #[test]
    fn waiting_is_the_time_below_five_centimetres_per_second() {
        let sc = Scenario::load("factory").expect("built in");
        let step = |v: f64| StepRecord {
            state: sc.start,
            control: [v, 0.0],
            status: StatusKind::Ok,
            solve_ms: 1.0,
            mm_iterations: 1,
            clearance: 1.0,
            progress: ProgressKind::Advancing,
            blocked_passages: 0,
            time_s: 0.0,
            closest_static: None,
            closest_moving: None,
        };
        let steps: Vec<StepRecord> = [0.0, 0.04, 0.06, -0.03, 0.8, 0.049].into_iter().map(step).collect();
        let run = Run {
            steps,
            final_state: sc.start,
            ledger: sc.mission.empty_ledger(),
            end: EndReason::StepCap,
            prediction: true,
            lidar: None,
        };
        let s = RunSummary::of(&sc, Scheme::Cld, &run);
        assert!((s.waiting_time_s - 4.0 * 0.2).abs() < 1e-12, "{}", s.waiting_time_s);
        assert!(s.closest_mover.is_none() && s.min_clearance_moving_m == f64::INFINITY);
        assert!(s.collision_events.is_empty() && s.collisions == 0);
    }
}
