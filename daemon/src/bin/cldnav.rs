//! The `cldnav` command-line tool: each subcommand is a few lines calling the library.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{anyhow, Context, Result};
use clap::{Parser, Subcommand};
use cldnav::model::learning::DataLedger;
use cldnav::planner::scheme::Scheme;
use cldnav::planner::{PlanOutcome, Planner, RobotState, Snapshot, WarmStart};
use cldnav::scenario::Scenario;
use cldnav::sim::closed_loop::{self, RunLimits};
use cldnav::sim::report::{self, SchemeRun, SweepRun};
use cldnav::sim::summary::{trajectory, RunSummary};
use cldnav::sim::sweep::SweepSpec;
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser)]
#[command(name = "cldnav", version, about = "Communication-and-learning dual-driven navigation planner")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// One replan from the scenario's start state.
    Solve {
        /// A scenario file, or the name of a built-in scenario (factory).
        #[arg(long, default_value = "factory")]
        scenario: String,
        /// Scheme: cld, rda-commu, rda, obca or pmm-commu (default: the scenario's).
        #[arg(long)]
        scheme: Option<String>,
        /// Print one JSON object instead of the human summary.
        #[arg(long)]
        json: bool,
    },
    /// Closed-loop runs of the schemes on a scenario: tables, figures and the paper's
    /// statements checked (DIR/summary.json, summary.md, trajectories.svg/.png, data.png,
    /// errors.png); with --sweep, one scheme's run repeated per value of a weight (DIR/sweep.*).
    Sim {
        /// A scenario file, or the name of a built-in scenario (factory, warehouse).
        #[arg(long, default_value = "factory")]
        scenario: String,
        /// Scheme: cld, rda-commu, rda, obca, pmm-commu, or all. With --sweep, the scheme swept
        /// (all means cld).
        #[arg(long, default_value = "all")]
        scheme: String,
        /// Directory to write into (created if needed).
        #[arg(long)]
        out: PathBuf,
        /// Sweep one weight: NAME=V1,V2,... with NAME alpha0..alpha3 (tracking, rate, learning,
        /// safety) or a weight's field name, e.g. alpha2=0,1,5,20.
        #[arg(long)]
        sweep: Option<String>,
    },
    /// Replan timing on the built-in factory scene, printed as JSON (percentiles, MM iterations,
    /// program sizes, growth with the horizon and with the obstacles). Build with --release.
    Bench {
        /// Repetitions of each cold replan.
        #[arg(long, default_value_t = 30)]
        repeats: usize,
    },
}

fn parse_scheme(s: &str) -> Result<Scheme> {
    Scheme::parse(s).ok_or_else(|| anyhow!("unknown scheme \"{s}\" (expected cld, rda-commu, rda, obca or pmm-commu)"))
}

fn solve(scenario: &str, scheme: Option<&str>, json: bool) -> Result<bool> {
    let mut sc = Scenario::load(scenario).with_context(|| format!("loading scenario \"{scenario}\""))?;
    if let Some(s) = scheme {
        sc.mission.scheme = parse_scheme(s)?;
    }
    let ledger = DataLedger::new(sc.mission.sensors.len(), sc.mission.models.len());
    let snapshot = Snapshot {
        state: RobotState { pose: sc.start, control: [0.0, 0.0], time_s: 0.0 },
        obstacles: &sc.obstacles,
        mission: &sc.mission,
        ledger: &ledger,
    };
    let outcome = Planner::new().plan(&snapshot, &mut WarmStart::default());
    if json {
        println!("{}", serde_json::to_string(&solve_json(&sc, &outcome))?);
    } else {
        print_human(&sc, &outcome);
    }
    Ok(matches!(outcome.status, cldnav::planner::PlanStatus::Ok | cldnav::planner::PlanStatus::Degraded))
}

/// One closed-loop run of the scenario's scheme with a progress bar on stderr (hidden when
/// stderr is not a terminal) and a line when it ends.
fn run_with_progress(sc: &Scenario, label: &str) -> Result<SchemeRun> {
    let m = &sc.mission;
    let start = cldnav::model::kinematics::position(&sc.start);
    let total = (start - m.goal()).norm().max(1e-9);
    let bar = ProgressBar::new(100).with_prefix(label.to_string()).with_style(
        ProgressStyle::with_template("{prefix:>16} [{bar:40}] {pos:>3}% {msg}")
            .map_err(|e| anyhow!("progress bar template: {e}"))?
            .progress_chars("=> "),
    );
    let mut step = 0usize;
    let run = closed_loop::run(sc, &RunLimits::default(), |rec, _, to_goal| {
        step += 1;
        bar.set_position(((1.0 - to_goal / total).clamp(0.0, 1.0) * 100.0) as u64);
        bar.set_message(format!(
            "step {step}, {:.1} s, {} ({:.0} ms)",
            step as f64 * m.settings.step_s,
            rec.status,
            rec.solve_ms
        ));
    });
    bar.finish_and_clear();
    let summary = RunSummary::of(sc, m.scheme, &run);
    eprintln!(
        "{label}: {:?} after {} steps ({:.1} s), {:.2} Mbit, min clearance {:.3} m",
        summary.end_reason,
        summary.steps,
        summary.time_s,
        summary.total_bits / 1e6,
        summary.min_clearance_m
    );
    Ok(SchemeRun { summary, trajectory: trajectory(&run) })
}

fn print_written(files: &[PathBuf]) {
    for f in files {
        eprintln!("wrote {}", f.display());
    }
}

fn sim(scenario: &str, scheme: &str, out: &Path, sweep: Option<&str>) -> Result<bool> {
    let base = Scenario::load(scenario).with_context(|| format!("loading scenario \"{scenario}\""))?;
    let single = if scheme == "all" { None } else { Some(parse_scheme(scheme)?) };
    match sweep {
        None => {
            let schemes = single.map_or(Scheme::ALL.to_vec(), |s| vec![s]);
            let mut runs = Vec::with_capacity(schemes.len());
            for s in schemes {
                let mut sc = base.clone();
                sc.mission.scheme = s;
                runs.push(run_with_progress(&sc, s.name())?);
            }
            let files = report::write_comparison(out, &base, &runs)?;
            print_written(&files);
            print!("{}", report::comparison_markdown(&base, &runs));
        }
        Some(text) => {
            let spec = SweepSpec::parse(text)?;
            let scheme = single.unwrap_or(Scheme::Cld);
            let mut runs = Vec::with_capacity(spec.values.len());
            for &value in &spec.values {
                let mut sc = base.clone();
                sc.mission.scheme = scheme;
                sc.mission.weights = spec.apply(&base.mission.weights, value)?;
                let run = run_with_progress(&sc, &format!("{}={value}", spec.name))?;
                runs.push(SweepRun { value, run });
            }
            let files = report::write_sweep(out, &base, &spec, scheme, &runs)?;
            print_written(&files);
            print!("{}", report::sweep_markdown(&base, &spec, scheme, &runs));
        }
    }
    Ok(true)
}

fn solve_json(sc: &Scenario, o: &PlanOutcome) -> serde_json::Value {
    let d = &o.diagnostics;
    let reason = match &o.status {
        cldnav::planner::PlanStatus::BadInput(r) => Some(r.clone()),
        _ => None,
    };
    serde_json::json!({
        "scenario": sc.mission.name,
        "scheme": sc.mission.scheme.name(),
        "status": o.status.name(),
        "reason": reason,
        "solve_ms": d.solve_ms,
        "mm_iterations": d.iterations.len(),
        "converged": d.converged,
        "seed": d.seed,
        "objective": d.objective,
        "states": o.plan.states,
        "controls": o.plan.controls,
        "clearance_m": o.plan.clearance,
        "rate_bps_hz": sc.mission.sensors.iter().zip(&o.plan.rates)
            .map(|(s, r)| (s.name.clone(), serde_json::json!(r)))
            .collect::<serde_json::Map<_, _>>(),
        "iterations": d.iterations,
        "obstacles_in_reach": d.obstacles_in_reach,
    })
}

fn print_human(sc: &Scenario, o: &PlanOutcome) {
    let d = &o.diagnostics;
    println!("scenario {} / scheme {}: {}", sc.mission.name, sc.mission.scheme, o.status.name());
    if let cldnav::planner::PlanStatus::BadInput(r) = &o.status {
        println!("  reason: {r}");
    }
    println!(
        "  solve {:.1} ms, {} MM iterations ({}), seed {}",
        d.solve_ms,
        d.iterations.len(),
        if d.converged { "converged" } else { "not converged" },
        d.seed
    );
    for (i, it) in d.iterations.iter().enumerate() {
        println!(
            "  iter {i}: {} in {} IP iterations, {:.1} ms, merit {:.5}, gap {:.4}, trust {:.3} m{}",
            it.solver_status,
            it.solver_iterations,
            it.solve_ms,
            it.merit,
            it.surrogate_gap,
            it.trust_position,
            if it.accepted { "" } else { " (rejected)" }
        );
    }
    if let Some(it) = d.iterations.last() {
        let s = &it.size;
        println!(
            "  program: {} variables, {} rows ({} eq, {} ineq, {} SOC, {} exp, {} power)",
            s.variables,
            s.rows,
            s.zero_rows,
            s.nonnegative_rows,
            s.second_order_cones,
            s.exponential_cones,
            s.power_cones
        );
    }
    let ob = &d.objective;
    println!(
        "  objective {:.5}: c0 {:.5}  c1 {:.4}  c2 {:.5}  c3 {:.4}  speed {:.5}  smooth {:.5}",
        ob.total, ob.c0, ob.c1, ob.c2, ob.c3, ob.speed, ob.smoothness
    );
    let min_c = o.plan.clearance.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "  min clearance {:.3} m over {} steps (d_min {})",
        min_c,
        o.plan.clearance.len(),
        sc.mission.settings.d_min
    );
    if let Some(last) = o.plan.states.last() {
        println!("  end of horizon: x {:.3}, y {:.3}, theta {:.3}", last[0], last[1], last[2]);
    }
    for (s, r) in sc.mission.sensors.iter().zip(&o.plan.rates) {
        let mean = r.iter().sum::<f64>() / r.len().max(1) as f64;
        println!("  sensor {}: mean rate {:.3} bit/s/Hz", s.name, mean);
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Solve { scenario, scheme, json } => solve(&scenario, scheme.as_deref(), json),
        Command::Sim { scenario, scheme, out, sweep } => sim(&scenario, &scheme, &out, sweep.as_deref()),
        Command::Bench { repeats } => {
            eprintln!("benchmarking (cold replans x{repeats}, one closed-loop run, scaling) ...");
            println!("{}", serde_json::to_string_pretty(&cldnav::bench::report(repeats.max(1))).expect("serializable"));
            Ok(true)
        }
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(2),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
