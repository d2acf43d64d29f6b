//! Replan workloads shared by the criterion benchmarks (`benches/replan.rs`) and `cldnav bench`,
//! which prints their percentiles as JSON.

use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::model::learning::{credit_step, DataLedger};
use crate::planner::{Planner, RobotState, Snapshot, WarmStart};
use crate::scenario::Scenario;
use crate::sim::closed_loop::{run, RunLimits};
use crate::stats::quantile;

/// One replan as it happened in a closed-loop run: the state, the warm start and the ledger the
/// planner saw.
#[derive(Debug, Clone)]
pub struct ReplanCase {
    /// The state at the replan.
    pub state: RobotState,
    /// The warm start before the replan.
    pub warm: WarmStart,
    /// The data collected before the replan.
    pub ledger: DataLedger,
}

/// Drives the scenario's mission in closed loop and records every replan's inputs, so that a
/// benchmark can re-solve warm replans one at a time.
pub fn closed_loop_cases(scenario: &Scenario, max_steps: usize) -> Vec<ReplanCase> {
    let m = &scenario.mission;
    let dt = m.settings.step_s;
    let mut planner = Planner::new();
    let mut warm = WarmStart::default();
    let mut ledger = m.empty_ledger();
    let mut state = RobotState { pose: scenario.start, control: [0.0, 0.0], time_s: 0.0 };
    let mut cases = Vec::new();
    for i in 0..max_steps {
        if (Vec2::new(state.pose[0], state.pose[1]) - m.goal()).norm() <= m.goal_tolerance {
            break;
        }
        cases.push(ReplanCase { state, warm: warm.clone(), ledger: ledger.clone() });
        let snap = Snapshot::new(state, &scenario.obstacles, m, &ledger);
        let out = planner.plan(&snap, &mut warm);
        let u = out.plan.controls[0];
        let next = m.robot.kinematics.step(state.pose, u, dt);
        let (from, to) = (Vec2::new(state.pose[0], state.pose[1]), Vec2::new(next[0], next[1]));
        credit_step(&mut ledger, &m.sensors, &m.models, &m.link, from, to, dt);
        state = RobotState { pose: next, control: u, time_s: (i + 1) as f64 * dt };
    }
    cases
}

/// The factory scenario with `count` small boxes scattered (deterministically) near the
/// reference line within the first horizon, off the line itself, instead of its own obstacles.
pub fn obstacle_field(count: usize) -> Scenario {
    let mut sc = Scenario::load("factory").expect("built-in scenario");
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut obstacles = Vec::with_capacity(count);
    while obstacles.len() < count {
        let x = 2.0 + 4.0 * next();
        let side = if next() < 0.5 { -1.0 } else { 1.0 };
        let y = 5.0 + side * (0.6 + 1.6 * next());
        let angle = next() * std::f64::consts::PI;
        let candidate = ConvexPolygon2::rectangle(Vec2::new(x, y), Vec2::new(0.3, 0.3), angle).expect("a box");
        let overlaps = obstacles.iter().any(|o: &ConvexPolygon2| (o.centroid() - candidate.centroid()).norm() < 0.5);
        if !overlaps {
            obstacles.push(candidate);
        }
    }
    sc.obstacles = obstacles;
    sc.obstacle_names = (0..count).map(|i| format!("box{i}")).collect();
    sc
}

/// Runs the mission in closed loop with default limits and returns the replan times, ms.
pub fn closed_loop_solve_ms(scenario: &Scenario) -> Vec<f64> {
    run(scenario, &RunLimits::default(), |_, _, _| {}).steps.iter().map(|s| s.solve_ms).collect()
}

/// Timing of one workload: replan times and what the programs looked like.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Timing {
    /// Replans measured.
    pub replans: usize,
    /// Median replan time, ms.
    pub p50_ms: f64,
    /// 90th percentile, ms.
    pub p90_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// Slowest, ms.
    pub max_ms: f64,
    /// Mean MM iterations per replan.
    pub mean_mm_iterations: f64,
    /// Median time of one MM iteration (build, solve, roll out, evaluate), ms.
    pub p50_ms_per_mm_iteration: f64,
    /// Share of the replans' wall time spent inside Clarabel (setup and solve), 0 to 1.
    pub clarabel_share: f64,
    /// Replans that repaired a plan dipping between two steps (`Diagnostics::repair_rounds`).
    pub repaired: usize,
    /// Replans the deadline cut short (MM stopped early).
    pub deadline_cut_short: usize,
    /// Replans that took longer than the deadline.
    pub deadline_overran: usize,
    /// The deadline in force, ms.
    pub deadline_ms: f64,
    /// Size of the last program solved.
    pub size: crate::problem::builder::ProgramSize,
}

fn timing(outcomes: &[crate::planner::PlanOutcome]) -> Timing {
    let mut total: Vec<f64> = outcomes.iter().map(|o| o.diagnostics.solve_ms).collect();
    let mut per_it: Vec<f64> =
        outcomes.iter().flat_map(|o| o.diagnostics.iterations.iter().map(|i| i.solve_ms)).collect();
    let its =
        outcomes.iter().map(|o| o.diagnostics.iterations.len()).sum::<usize>() as f64 / outcomes.len().max(1) as f64;
    let size = outcomes.iter().rev().find_map(|o| o.diagnostics.iterations.last()).map(|i| i.size).unwrap_or_default();
    let solver_ms: f64 = outcomes.iter().flat_map(|o| o.diagnostics.iterations.iter().map(|i| i.solver_ms)).sum();
    let wall_ms: f64 = total.iter().sum();
    Timing {
        replans: outcomes.len(),
        p50_ms: quantile(&mut total, 0.5),
        p90_ms: quantile(&mut total, 0.9),
        p99_ms: quantile(&mut total, 0.99),
        max_ms: quantile(&mut total, 1.0),
        mean_mm_iterations: its,
        p50_ms_per_mm_iteration: quantile(&mut per_it, 0.5),
        // `solver_ms > 0.0`: an empty sum of f64 is -0.0, which printed as "-0%".
        clarabel_share: if wall_ms > 0.0 && solver_ms > 0.0 { solver_ms / wall_ms } else { 0.0 },
        repaired: outcomes.iter().filter(|o| o.diagnostics.repair_rounds > 0).count(),
        deadline_cut_short: outcomes.iter().filter(|o| o.diagnostics.deadline.cut_short).count(),
        deadline_overran: outcomes.iter().filter(|o| o.diagnostics.deadline.overran).count(),
        deadline_ms: outcomes.first().map_or(f64::NAN, |o| o.diagnostics.deadline.deadline_ms),
        size,
    }
}

fn cold_outcomes(sc: &Scenario, planner: &mut Planner, repeats: usize) -> Vec<crate::planner::PlanOutcome> {
    let ledger = sc.mission.empty_ledger();
    let snap = Snapshot::new(sc.start_state(), &sc.obstacles, &sc.mission, &ledger);
    (0..repeats).map(|_| planner.plan(&snap, &mut WarmStart::default())).collect()
}

/// The closed-loop workload of one scenario: every replan of a closed-loop run to the goal.
struct ClosedLoop<'a> {
    name: &'a str,
    scenario: &'a Scenario,
    cases: Vec<ReplanCase>,
}

/// Re-solves every closed-loop replan of each scenario from its recorded warm start, the
/// scenarios alternating replan by replan (A1 B1 A2 B2 ...), so that a change of load during the
/// run falls on all of them alike; returns one timing per scenario.
fn closed_loop_timings(planner: &mut Planner, loops: &[ClosedLoop<'_>]) -> Vec<serde_json::Value> {
    let mut outcomes: Vec<Vec<crate::planner::PlanOutcome>> = loops.iter().map(|_| Vec::new()).collect();
    let longest = loops.iter().map(|l| l.cases.len()).max().unwrap_or(0);
    for i in 0..longest {
        for (l, out) in loops.iter().zip(outcomes.iter_mut()) {
            if let Some(c) = l.cases.get(i) {
                let mut w = c.warm.clone();
                let snap = Snapshot::new(c.state, &l.scenario.obstacles, &l.scenario.mission, &c.ledger);
                out.push(planner.plan(&snap, &mut w));
            }
        }
    }
    loops
        .iter()
        .zip(&outcomes)
        .map(|(l, o)| {
            serde_json::json!({
                "scenario": l.name,
                "scheme": l.scenario.mission.scheme,
                "horizon": l.scenario.mission.settings.horizon,
                "timing": timing(o),
            })
        })
        .collect()
}

/// The benchmark report of `cldnav bench`: the machine it ran on; for each of `scenarios`
/// (name and scenario; the first one is the reference), every replan of a closed-loop run to
/// the goal re-solved from its recorded warm start, the scenarios alternating; and on the first
/// scenario the cold replan (from the start, `repeats` times) and its growth with the horizon
/// (10, 20, 40); and the cold replan on `factory` with 4, 8, 16, 32 boxes near the path.
pub fn report(repeats: usize, scenarios: &[(String, Scenario)]) -> serde_json::Value {
    let machine = super::machine::Machine::now();
    let mut planner = Planner::new();
    let loops: Vec<ClosedLoop<'_>> = scenarios
        .iter()
        .map(|(name, sc)| ClosedLoop { name, scenario: sc, cases: closed_loop_cases(sc, 600) })
        .collect();
    let closed_loop = closed_loop_timings(&mut planner, &loops);
    let Some((first_name, sc)) = scenarios.first() else {
        return serde_json::json!({ "machine": machine, "closed_loop": closed_loop });
    };
    let cold = timing(&cold_outcomes(sc, &mut planner, repeats));
    let horizon: Vec<serde_json::Value> = [10, 20, 40]
        .into_iter()
        .map(|h| {
            let mut s = sc.clone();
            s.mission.settings.horizon = h;
            serde_json::json!({ "horizon": h, "timing": timing(&cold_outcomes(&s, &mut planner, repeats)) })
        })
        .collect();
    let obstacles: Vec<serde_json::Value> = [4, 8, 16, 32]
        .into_iter()
        .map(|n| {
            let s = obstacle_field(n);
            serde_json::json!({ "obstacles": n, "timing": timing(&cold_outcomes(&s, &mut planner, repeats)) })
        })
        .collect();
    serde_json::json!({
        "machine": machine,
        "closed_loop": closed_loop,
        "cold_replan": { "scenario": first_name, "horizon": sc.mission.settings.horizon, "timing": cold },
        "horizon_scaling": horizon,
        "obstacle_scaling": obstacles,
    })
}

/// The solve loop with and without the trace writer, side by side: every closed-loop replan of
/// `factory` re-solved `rounds` times in alternation, once with its solve record built and
/// handed to a [`crate::trace::TraceWriter`] (writing to `path`), once without. Returns the median
/// loop times (ms) untraced and traced, the records dropped and the bytes per solve; fails when the
/// trace file cannot be created or finished.
pub fn trace_overhead(path: &std::path::Path, rounds: usize) -> Result<serde_json::Value, crate::trace::TraceError> {
    let sc = Scenario::load("factory").expect("built-in scenario");
    let cases = closed_loop_cases(&sc, 600);
    let writer = crate::trace::TraceWriter::create(path, crate::trace::writer::QUEUE)?;
    writer.config(crate::trace::ConfigRecord { version: 1, mission: sc.mission.clone() });
    let mut planner = Planner::new();
    let (mut off, mut on) = (Vec::new(), Vec::new());
    for round in 0..rounds.max(1) {
        for (i, c) in cases.iter().enumerate() {
            for traced in [round % 2 == 0, round % 2 == 1] {
                let mut warm = c.warm.clone();
                let started = std::time::Instant::now();
                let snap = Snapshot::new(c.state, &sc.obstacles, &sc.mission, &c.ledger);
                let before = warm.state();
                let outcome = planner.plan(&snap, &mut warm);
                if traced {
                    let solve = crate::trace::SolveEvent {
                        state: Some(c.state),
                        obstacles: &sc.obstacles,
                        motions: &[],
                        obstacles_time_s: 0.0,
                        mission: &sc.mission,
                        config_version: 1,
                        ledger: &c.ledger,
                        warm: before,
                        outcome: &outcome,
                        plan_sequence: (round * cases.len() + i) as u64 + 1,
                        state_sequence: i as u64 + 1,
                    };
                    writer.solve(crate::trace::SolveRecord::new(&solve, (c.state.time_s * 1e9) as u64));
                }
                let ms = started.elapsed().as_secs_f64() * 1e3;
                if traced {
                    on.push(ms)
                } else {
                    off.push(ms)
                }
            }
        }
    }
    let dropped = writer.dropped();
    let stats = writer.finish()?;
    let (p_off, p_on) = (quantile(&mut off, 0.5), quantile(&mut on, 0.5));
    Ok(serde_json::json!({
        "replans_each": off.len(),
        "untraced_p50_ms": p_off,
        "traced_p50_ms": p_on,
        "slowdown_percent": (p_on / p_off - 1.0) * 100.0,
        "dropped": dropped,
        "bytes_per_solve": stats.bytes as f64 / stats.solves_written.max(1) as f64,
    }))
}
