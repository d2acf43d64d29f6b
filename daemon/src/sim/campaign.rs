//! The movers' campaign: every scheme in closed loop on random timed traffic (`traffic.rs`),
//! each contact judged in hindsight (`hindsight.rs`), and the report per class and scheme.
//!
//! Per run it counts what a robot team asks of a planner among movers: whether the robot got to
//! the goal, whether it touched anything and whether that could have been avoided, how long it
//! stood where a mover was about to drive (stopped, with a mover's true shape reaching its
//! footprint within [`SWEEP_LOOKAHEAD_S`]), how long it waited, how the run ended (a reported
//! stall, a silent deadlock, the step cap), and the data it collected.

use serde::Serialize;

use super::closed_loop::{run, EndReason, Run, RunLimits};
use super::hindsight::{self, Hindsight};
use super::summary::WAITING_SPEED;
use super::traffic::{scene_toml, TrafficClass};
use super::world::World;
use crate::model::geometry::{separation, Pose2};
use crate::planner::scheme::Scheme;
use crate::scenario::{Scenario, ScenarioError};

/// How far ahead a mover's true motion counts for "standing in its sweep", seconds.
pub const SWEEP_LOOKAHEAD_S: f64 = 3.0;

/// One run of the campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampaignRun {
    /// The traffic class.
    pub class: TrafficClass,
    /// The scene's seed.
    pub seed: u64,
    /// The scheme.
    pub scheme: &'static str,
    /// Whether the robot can reverse (odd seeds).
    pub reverse: bool,
    /// How the run ended.
    pub end: EndReason,
    /// The contact's hindsight verdict, if the run ended in one.
    pub contact: Option<Hindsight>,
    /// Time stood still where a mover's true shape reached the footprint within
    /// [`SWEEP_LOOKAHEAD_S`], seconds.
    pub stood_in_sweep_s: f64,
    /// Time spent waiting (applied speed below the summary's waiting speed), seconds.
    pub waiting_s: f64,
    /// Simulated time of the run, seconds.
    pub time_s: f64,
    /// Data collected, bits.
    pub data_bits: f64,
}

/// The scenario of one scene.
pub fn scene(class: TrafficClass, seed: u64) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml(&scene_toml(class, seed))
}

/// One closed-loop run of `scheme` on the scene, with its hindsight verdict.
pub fn run_scene(
    class: TrafficClass,
    seed: u64,
    scheme: Scheme,
    limits: &RunLimits,
) -> Result<CampaignRun, ScenarioError> {
    let mut sc = scene(class, seed)?;
    sc.mission.scheme = scheme;
    let r = run(&sc, limits, |_, _, _| {});
    let contact = if r.end == EndReason::Collision { hindsight::check(&sc, &r) } else { None };
    let dt = sc.mission.settings.step_s;
    Ok(CampaignRun {
        class,
        seed,
        scheme: scheme.name(),
        reverse: sc.mission.robot.limits.min[0] < 0.0,
        end: r.end,
        contact,
        stood_in_sweep_s: stood_in_sweep(&sc, &r) as f64 * dt,
        waiting_s: r.steps.iter().filter(|s| s.control[0].abs() < WAITING_SPEED).count() as f64 * dt,
        time_s: r.steps.len() as f64 * dt,
        data_bits: r.ledger.bits_per_sensor.iter().sum(),
    })
}

/// Steps at which the robot stood still where a mover's true shape reaches its footprint within
/// [`SWEEP_LOOKAHEAD_S`] (sampled at the step).
fn stood_in_sweep(sc: &Scenario, r: &Run) -> usize {
    let world = World::new(sc);
    let dt = sc.mission.settings.step_s;
    let ahead = (SWEEP_LOOKAHEAD_S / dt).round() as usize;
    let footprint = &sc.mission.robot.footprint;
    let movers: Vec<usize> = (0..sc.obstacles.len()).filter(|&i| world.mover(i).is_some()).collect();
    r.steps
        .iter()
        .filter(|s| s.control[0].abs() < WAITING_SPEED)
        .filter(|s| {
            let pose = Pose2::new(s.state[0], s.state[1], s.state[2]);
            movers.iter().any(|&i| {
                (1..=ahead).any(|k| {
                    world
                        .obstacle_at(i, s.time_s + k as f64 * dt)
                        .is_some_and(|o| separation(footprint, pose, &o).distance <= 0.0)
                })
            })
        })
        .count()
}

/// The report's table: one row per class and scheme.
pub fn table_markdown(runs: &[CampaignRun]) -> String {
    let mut out = String::from(
        "| class | scheme | runs | goal | avoidable contacts | unavoidable contacts | stood in a sweep (s, total) | waiting (s, \
         mean) | reported stalls | silent deadlocks | step cap | data (Mbit, mean) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut classes: Vec<TrafficClass> = runs.iter().map(|r| r.class).collect();
    classes.sort();
    classes.dedup();
    for class in classes {
        for scheme in Scheme::ALL {
            let rows: Vec<&CampaignRun> =
                runs.iter().filter(|r| r.class == class && r.scheme == scheme.name()).collect();
            if rows.is_empty() {
                continue;
            }
            out.push_str(&row(class.name(), scheme, &rows));
        }
    }
    for scheme in Scheme::ALL {
        let rows: Vec<&CampaignRun> = runs.iter().filter(|r| r.scheme == scheme.name()).collect();
        if !rows.is_empty() {
            out.push_str(&row("**all**", scheme, &rows));
        }
    }
    out
}

fn row(class: &str, scheme: Scheme, rows: &[&CampaignRun]) -> String {
    let n = rows.len();
    let count = |f: &dyn Fn(&CampaignRun) -> bool| rows.iter().filter(|r| f(r)).count();
    let avoidable = count(&|r| r.contact.as_ref().is_some_and(|c| c.avoidable));
    let unavoidable = count(&|r| r.contact.as_ref().is_some_and(|c| !c.avoidable));
    let mean = |f: &dyn Fn(&CampaignRun) -> f64| rows.iter().map(|r| f(r)).sum::<f64>() / n.max(1) as f64;
    format!(
        "| {class} | {} | {n} | {} | {avoidable} | {unavoidable} | {:.1} | {:.1} | {} | {} | {} | {:.2} |\n",
        scheme.name(),
        count(&|r| r.end == EndReason::Goal),
        rows.iter().map(|r| r.stood_in_sweep_s).sum::<f64>(),
        mean(&|r| r.waiting_s),
        count(&|r| r.end == EndReason::Stalled),
        count(&|r| r.end == EndReason::Deadlock),
        count(&|r| r.end == EndReason::StepCap),
        mean(&|r| r.data_bits) / 1e6,
    )
}
