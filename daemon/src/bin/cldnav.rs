//! The `cldnav` command-line tool: each subcommand is a few lines calling the library.

use std::process::ExitCode;

use anyhow::{anyhow, Context, Result};
use clap::{Parser, Subcommand};
use cldnav::fit::channel::{fit_channel, SensorLayout};
use cldnav::fit::generate::{check_sensors_match, generate_samples, GenerateOptions};
use cldnav::fit::learning::fit_learning;
use cldnav::fit::regions::{agreement, probe_grid, Floor};
use cldnav::fit::regions_svg::regions_svg;
use cldnav::fit::samples::{format_channel_samples, parse_channel_samples, parse_learning_results};
use cldnav::fit::scenario_copy::{write_channel_fit, write_learning_fit};
use cldnav::model::learning::DataLedger;
use cldnav::planner::scheme::Scheme;
use cldnav::planner::{PlanOutcome, Planner, RobotState, Snapshot, WarmStart};
use cldnav::scenario::{load_text, Scenario};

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
    /// Replan timing on the built-in factory scene, printed as JSON (percentiles, MM iterations,
    /// program sizes, growth with the horizon and with the obstacles). Build with --release.
    Bench {
        /// Repetitions of each cold replan.
        #[arg(long, default_value_t = 30)]
        repeats: usize,
    },
    /// Fit channel or learning models from data (docs/fitting.md).
    Fit {
        #[command(subcommand)]
        what: FitCommand,
    },
    /// Draw each sensor's LoS/NLoS regions (the scenario's, or derived from the obstacles) as SVG.
    Regions {
        /// A scenario file, or the name of a built-in scenario.
        #[arg(long)]
        scenario: String,
        /// The SVG file to write.
        #[arg(long)]
        out: String,
    },
    /// Write synthetic received-power samples with log-normal shadowing (docs/fitting.md).
    GenSamples {
        /// The scenario the samples are for (its floor and sensor names).
        #[arg(long)]
        scenario: String,
        /// The scenario whose channel generates the samples (default: --scenario's own).
        #[arg(long)]
        truth: Option<String>,
        /// Standard deviation of the shadowing, dB.
        #[arg(long)]
        noise_db: f64,
        /// Number of samples, all sensors together.
        #[arg(long)]
        n: usize,
        /// The CSV file to write.
        #[arg(long)]
        out: String,
        /// Seed of the generator.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

#[derive(Subcommand)]
enum FitCommand {
    /// Path loss (beta, alpha) per sensor and region from received-power samples.
    Channel {
        /// A scenario file, or the name of a built-in scenario.
        #[arg(long)]
        scenario: String,
        /// CSV with columns x, y, sensor, rx_dbm.
        #[arg(long)]
        samples: String,
        /// Write a copy of the scenario with the fitted parameters here.
        #[arg(long)]
        out: Option<String>,
    },
    /// Learning curves Psi = a n^-b per model from classification results.
    Learning {
        /// CSV with columns model, samples, error.
        #[arg(long)]
        results: String,
        /// The scenario to copy with the fitted (a, b) (needs --out).
        #[arg(long, requires = "out")]
        scenario: Option<String>,
        /// Write the copy here (needs --scenario).
        #[arg(long, requires = "scenario")]
        out: Option<String>,
    },
}

fn load(scenario: &str) -> Result<Scenario> {
    Scenario::load(scenario).with_context(|| format!("loading scenario \"{scenario}\""))
}

fn read(path: &str) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("reading {path}"))
}

fn write(path: &str, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {path}"))
}

fn layouts(sc: &Scenario, floor: &Floor) -> Result<Vec<SensorLayout>> {
    sc.mission.sensors.iter().map(|s| Ok(SensorLayout::of(s, sc, floor)?)).collect()
}

fn fit_channel_command(scenario: &str, samples: &str, out: Option<&str>) -> Result<bool> {
    let sc = load(scenario)?;
    let data = parse_channel_samples(&read(samples)?, &sc.mission.sensors).with_context(|| format!("in {samples}"))?;
    let floor = Floor::of_scenario(&sc);
    let layouts = layouts(&sc, &floor)?;
    let fits = fit_channel(&data, &sc.mission.sensors, &layouts, &sc.mission.link);
    print!("{}", cldnav::fit::channel::format_report(&fits, &sc.mission.sensors));
    if let Some(out) = out {
        write(out, &write_channel_fit(&load_text(scenario)?, &fits, &layouts)?)?;
        let written = fits.iter().filter(|g| g.writable().is_some()).count();
        println!("wrote {out}: {written} of {} fits", fits.len());
    }
    Ok(true)
}

fn fit_learning_command(results: &str, scenario: Option<&str>, out: Option<&str>) -> Result<bool> {
    let data = parse_learning_results(&read(results)?).with_context(|| format!("in {results}"))?;
    let fits = fit_learning(&data);
    print!("{}", cldnav::fit::learning::format_report(&fits));
    if let (Some(scenario), Some(out)) = (scenario, out) {
        write(out, &write_learning_fit(&load_text(scenario)?, &fits)?)?;
        let written = fits.iter().filter(|m| m.writable().is_some()).count();
        println!("wrote {out}: {written} of {} models", fits.len());
    }
    Ok(true)
}

fn regions_command(scenario: &str, out: &str) -> Result<bool> {
    let sc = load(scenario)?;
    let floor = Floor::of_scenario(&sc);
    let layouts = layouts(&sc, &floor)?;
    let (nx, ny) = probe_grid(&floor);
    let agreements: Vec<_> = sc
        .mission
        .sensors
        .iter()
        .zip(&layouts)
        .map(|(s, l)| agreement(s.position, &l.regions, &sc.obstacles, &floor, nx, ny))
        .collect();
    for ((s, l), a) in sc.mission.sensors.iter().zip(&layouts).zip(&agreements) {
        let source = if l.derived { "derived" } else { "from the scenario" };
        println!(
            "sensor {}: {} regions {source}; {} of {} probes NLoS by ray cast; {} disagree with the regions",
            s.name,
            l.regions.len(),
            a.nlos,
            a.probes,
            a.disagreements
        );
    }
    write(out, &regions_svg(&sc, &floor, &layouts, &agreements))?;
    println!("wrote {out}");
    Ok(true)
}

fn gen_samples_command(
    scenario: &str,
    truth: Option<&str>,
    noise_db: f64,
    n: usize,
    out: &str,
    seed: u64,
) -> Result<bool> {
    let sc = load(scenario)?;
    let truth = truth.map(load).transpose()?.unwrap_or_else(|| sc.clone());
    check_sensors_match(&truth.mission.sensors, &sc.mission.sensors)?;
    let opts = GenerateOptions { n, noise_db, seed, floor: Floor::of_scenario(&sc) };
    let samples = generate_samples(&truth, &opts)?;
    write(out, &format_channel_samples(&samples, &truth.mission.sensors))?;
    println!("wrote {n} samples ({noise_db} dB shadowing, seed {seed}) to {out}");
    Ok(true)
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
        Command::Bench { repeats } => {
            eprintln!("benchmarking (cold replans x{repeats}, one closed-loop run, scaling) ...");
            println!("{}", serde_json::to_string_pretty(&cldnav::bench::report(repeats.max(1))).expect("serializable"));
            Ok(true)
        }
        Command::Fit { what: FitCommand::Channel { scenario, samples, out } } => {
            fit_channel_command(&scenario, &samples, out.as_deref())
        }
        Command::Fit { what: FitCommand::Learning { results, scenario, out } } => {
            fit_learning_command(&results, scenario.as_deref(), out.as_deref())
        }
        Command::Regions { scenario, out } => regions_command(&scenario, &out),
        Command::GenSamples { scenario, truth, noise_db, n, out, seed } => {
            gen_samples_command(&scenario, truth.as_deref(), noise_db, n, &out, seed)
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
