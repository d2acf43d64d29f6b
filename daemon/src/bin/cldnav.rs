//! The `cldnav` command-line tool: each subcommand is a few lines calling the library.

use std::path::{Path, PathBuf};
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
enum TraceCommand {
    /// Counts, time span, statuses, solve-time percentiles, clearance, data, drops.
    Summary {
        /// The trace.
        file: PathBuf,
        /// One JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Re-solve every record with the recorded configuration (or a changed one) and report how
    /// far the new plans are from the recorded ones.
    Replay {
        /// The trace.
        file: PathBuf,
        /// Plan with this scheme instead.
        #[arg(long)]
        scheme: Option<String>,
        /// Change a weight, e.g. --set alpha1=0.5 (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// One JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Write DIR/solves.csv and DIR/plan_steps.csv.
    Export {
        /// The trace.
        file: PathBuf,
        /// Directory to write.
        #[arg(long)]
        out: PathBuf,
    },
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
    /// Run the planner daemon over iceoryx2 shared memory until SIGINT or SIGTERM.
    Daemon {
        /// A scenario file, or the name of a built-in scenario (factory).
        #[arg(long, default_value = "factory")]
        scenario: String,
        /// Prefix of the service names.
        #[arg(long, default_value = cldnav::service::DEFAULT_PREFIX)]
        prefix: String,
        /// Scheme (default: the scenario's).
        #[arg(long)]
        scheme: Option<String>,
        /// Log level (error, warn, info, debug, trace); RUST_LOG overrides it.
        #[arg(long, default_value = "info")]
        log_level: String,
        /// Record every solve into this MCAP file (flushed and indexed at shutdown).
        #[arg(long)]
        trace: Option<PathBuf>,
    },
    /// Start the daemon on a scenario and a simulated robot as a separate process that drives
    /// with its plans through shared memory; prints progress and a summary.
    Demo {
        /// A scenario file, or the name of a built-in scenario (factory).
        #[arg(long, default_value = "factory")]
        scenario: String,
        /// State publications per second (default: 1 / T0, lockstep with the planner).
        #[arg(long)]
        rate_hz: Option<f64>,
        /// Do not pace the robot in real time (lockstep mode only).
        #[arg(long)]
        fast: bool,
        /// The robot polls shared memory for its plan instead of blocking on the plan-ready
        /// event: no wake-up latency, one core busy while the daemon solves (lockstep mode only).
        #[arg(long)]
        spin: bool,
        /// Directory for the daemon's log, the trace and the summary.
        #[arg(long, default_value = "out/demo")]
        out: std::path::PathBuf,
        /// Do not record the MCAP trace (it is on by default: DIR/trace.mcap).
        #[arg(long)]
        no_trace: bool,
    },
    /// Round trip of the plan type between two processes over iceoryx2 (event-woken and
    /// busy-polling), printed as JSON.
    BenchIpc {
        /// Round trips to time.
        #[arg(long, default_value_t = 2000)]
        rounds: usize,
        /// Internal: run as the echo process on this prefix.
        #[arg(long, hide = true)]
        echo: Option<String>,
        /// Internal: the echo process busy-polls.
        #[arg(long, hide = true)]
        busy: bool,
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
        /// Record every replan into an MCAP trace; with several runs, one file each, named
        /// FILE-<scheme>.mcap (or FILE-<weight>=<value>.mcap for a sweep).
        #[arg(long)]
        trace: Option<PathBuf>,
    },
    /// Replan timing on the built-in factory scene, printed as JSON (percentiles, MM iterations,
    /// program sizes, growth with the horizon and with the obstacles). Build with --release.
    Bench {
        /// Repetitions of each cold replan.
        #[arg(long, default_value_t = 30)]
        repeats: usize,
        /// Instead: the solve loop with and without the trace writer, side by side, writing the
        /// trace to this file.
        #[arg(long)]
        trace_overhead: Option<PathBuf>,
    },
    /// Read an MCAP trace back: summary, replay, CSV export.
    Trace {
        #[command(subcommand)]
        what: TraceCommand,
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

/// One closed-loop run of the scenario's scheme with a progress bar on stderr (hidden when
/// stderr is not a terminal) and a line when it ends.
fn run_with_progress(sc: &Scenario, label: &str, trace: Option<&Path>) -> Result<SchemeRun> {
    let m = &sc.mission;
    let start = cldnav::model::kinematics::position(&sc.start);
    let total = (start - m.goal()).norm().max(1e-9);
    let bar = ProgressBar::new(100).with_prefix(label.to_string()).with_style(
        ProgressStyle::with_template("{prefix:>16} [{bar:40}] {pos:>3}% {msg}")
            .map_err(|e| anyhow!("progress bar template: {e}"))?
            .progress_chars("=> "),
    );
    let mut step = 0usize;
    let writer = trace.map(|p| cldnav::trace::TraceWriter::create(p, 1 << 16)).transpose()?;
    let run = closed_loop::run_traced(sc, &RunLimits::default(), writer.as_ref(), |rec, _, to_goal| {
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
    if let (Some(w), Some(p)) = (writer, trace) {
        let stats = w.finish()?;
        eprintln!(
            "{label}: trace {} ({} records, {} dropped, {} bytes)",
            p.display(),
            stats.solves_written,
            stats.solves_dropped,
            stats.bytes
        );
    }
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

/// The trace file of one run: FILE itself for a single run, FILE-<label>.mcap otherwise.
fn trace_path(trace: Option<&Path>, label: &str, several: bool) -> Option<PathBuf> {
    let t = trace?;
    if !several {
        return Some(t.to_path_buf());
    }
    let stem = t.file_stem().map_or("trace".into(), |s| s.to_string_lossy().into_owned());
    Some(t.with_file_name(format!("{stem}-{label}.mcap")))
}

fn sim(scenario: &str, scheme: &str, out: &Path, sweep: Option<&str>, trace: Option<&Path>) -> Result<bool> {
    let base = Scenario::load(scenario).with_context(|| format!("loading scenario \"{scenario}\""))?;
    let single = if scheme == "all" { None } else { Some(parse_scheme(scheme)?) };
    match sweep {
        None => {
            let schemes = single.map_or(Scheme::ALL.to_vec(), |s| vec![s]);
            let mut runs = Vec::with_capacity(schemes.len());
            let several = schemes.len() > 1;
            for s in schemes {
                let mut sc = base.clone();
                sc.mission.scheme = s;
                runs.push(run_with_progress(&sc, s.name(), trace_path(trace, s.name(), several).as_deref())?);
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
                let label = format!("{}={value}", spec.name);
                let run = run_with_progress(&sc, &label, trace_path(trace, &label, true).as_deref())?;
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

/// `CLDNAV_DUMP_PROGRAMS`: a directory that receives every conic program solved, in Clarabel's
/// JSON format (read here, at the binary's edge; the planner reads no environment).
fn program_dump_dir() -> Option<PathBuf> {
    std::env::var_os("CLDNAV_DUMP_PROGRAMS").map(PathBuf::from)
}

fn daemon(
    scenario: &str,
    prefix: &str,
    scheme: Option<&str>,
    log_level: &str,
    trace: Option<&std::path::Path>,
) -> Result<bool> {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .or_else(|_| tracing_subscriber::EnvFilter::try_new(log_level))
        .with_context(|| format!("bad log level \"{log_level}\""))?;
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(ansi).init();
    let mut sc = Scenario::load(scenario).with_context(|| format!("loading scenario \"{scenario}\""))?;
    if let Some(s) = scheme {
        sc.mission.scheme = parse_scheme(s)?;
    }
    let settings = cldnav::service::DaemonSettings {
        prefix: prefix.to_string(),
        program_dump: program_dump_dir(),
        ..Default::default()
    };
    let mut tracer = match trace {
        Some(path) => Some(cldnav::trace::DaemonTracer::new(cldnav::trace::TraceWriter::create(
            path,
            cldnav::trace::writer::QUEUE,
        )?)),
        None => None,
    };
    let served = cldnav::service::run(sc.mission, sc.obstacles, &settings, |e| {
        if let Some(t) = tracer.as_mut() {
            t.observe(e);
        }
    });
    if let Some(t) = tracer {
        let stats = t.finish()?;
        tracing::info!(
            written = stats.solves_written,
            dropped = stats.solves_dropped,
            bytes = stats.bytes,
            "trace finished"
        );
    }
    served?;
    Ok(true)
}

fn demo(
    scenario: &str,
    rate_hz: Option<f64>,
    fast: bool,
    spin: bool,
    out: &std::path::Path,
    trace: bool,
) -> Result<bool> {
    let sc = Scenario::load(scenario).with_context(|| format!("loading scenario \"{scenario}\""))?;
    let t0 = sc.mission.settings.step_s;
    let rate_hz = rate_hz.unwrap_or(1.0 / t0);
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1000.0) {
        return Err(anyhow!("--rate-hz must be in (0, 1000], got {rate_hz}"));
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let prefix = format!("cldnav-demo-{}", std::process::id());
    let log_path = out.join("daemon.log");
    let log = std::fs::File::create(&log_path).with_context(|| format!("creating {}", log_path.display()))?;
    let exe = std::env::current_exe().context("locating the cldnav binary")?;
    eprintln!("starting the daemon (prefix {prefix}, log {})", log_path.display());
    let trace_path = out.join("trace.mcap");
    let mut args: Vec<std::ffi::OsString> =
        ["daemon", "--scenario", scenario, "--prefix", &prefix].iter().map(Into::into).collect();
    if trace {
        args.push("--trace".into());
        args.push(trace_path.clone().into());
    }
    let mut child = std::process::Command::new(exe)
        .args(&args)
        .stdout(log.try_clone()?)
        .stderr(log)
        .spawn()
        .context("starting the daemon process")?;
    let result = (|| -> Result<cldnav::sim::demo::DemoSummary> {
        let mut client = cldnav::sim::demo::connect_when_ready(&prefix, sc.start, std::time::Duration::from_secs(20))
            .map_err(|e| anyhow!(e))?;
        let settings = cldnav::sim::demo::RobotSettings {
            rate_hz,
            fast,
            max_steps: (120.0 / (1.0 / rate_hz)) as usize,
            plan_timeout: std::time::Duration::from_secs(2),
            spin,
        };
        eprintln!(
            "driving {} at {rate_hz} Hz{}{} ...",
            sc.mission.name,
            if fast { " (unpaced)" } else { "" },
            if spin { ", polling for plans" } else { "" }
        );
        let every = (rate_hz as usize).max(1);
        cldnav::sim::demo::drive(&mut client, &sc, &settings, |step, left, status| {
            if step % every == 0 {
                eprintln!("  t = {:5.1} s  {:6.2} m to go  last plan {status}", step as f64 / rate_hz, left);
            }
        })
        .map_err(|e| anyhow!(e))
    })();
    // SIGINT: the daemon's iceoryx2 signal handling stops its loop and it shuts down cleanly.
    let _ = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    let status = child.wait().context("waiting for the daemon")?;
    let summary = result?;
    let summary_path = out.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)?)?;
    println!(
        "demo on {}: {:?} after {} steps ({:.1} s simulated, {:.1} s wall)",
        sc.mission.name, summary.end, summary.steps, summary.time_s, summary.wall_s
    );
    for (name, bits) in &summary.data_bits {
        println!("  data from {name}: {:.3} Mbit", bits / 1e6);
    }
    for (name, e) in &summary.classification_error {
        println!("  classification error of {name}: {e:.4}");
    }
    let p = |v: &[f64; 4]| format!("p50 {:.2}  p90 {:.2}  p99 {:.2}  max {:.2}", v[0], v[1], v[2], v[3]);
    println!("  solve ms:        {}", p(&summary.solve_ms));
    println!("  round trip ms:   {}", p(&summary.round_trip_ms));
    println!("  overhead us:     {}", p(&summary.overhead_us));
    println!("    wake-up us:    {}", p(&summary.wake_us));
    println!("    daemon us:     {}", p(&summary.daemon_us));
    println!("    delivery us:   {}", p(&summary.delivery_us));
    println!(
        "  plans {} for {} states ({} skipped by the daemon, {} ticks without a new plan); statuses {:?}",
        summary.plans_received,
        summary.states_published,
        summary.states_skipped_by_daemon,
        summary.ticks_without_new_plan,
        summary.statuses
    );
    println!("  min clearance {:.3} m; daemon exited with {status}", summary.min_clearance_m);
    println!(
        "  wrote {}, {}{}",
        summary_path.display(),
        out.join("daemon.log").display(),
        if trace { format!(" and {} (cldnav trace summary {0})", trace_path.display()) } else { String::new() }
    );
    Ok(summary.end == cldnav::sim::demo::DemoEnd::Goal)
}

fn bench_ipc(rounds: usize, echo: Option<&str>, busy: bool) -> Result<bool> {
    if let Some(prefix) = echo {
        cldnav::bench_ipc::echo(prefix, rounds, busy).map_err(|e| anyhow!(e))?;
        return Ok(true);
    }
    let exe = std::env::current_exe().context("locating the cldnav binary")?;
    let event = cldnav::bench_ipc::measure(&exe, rounds.max(1), false).map_err(|e| anyhow!(e))?;
    let busy = cldnav::bench_ipc::measure(&exe, rounds.max(1), true).map_err(|e| anyhow!(e))?;
    println!("{}", serde_json::to_string_pretty(&serde_json::json!({ "plan_round_trip": [event, busy] }))?);
    Ok(true)
}

fn trace_command(what: TraceCommand) -> Result<bool> {
    match what {
        TraceCommand::Summary { file, json } => {
            let t = cldnav::trace::read(&file)?;
            let s = cldnav::trace::summary::summarize(&t);
            if json {
                println!("{}", serde_json::to_string_pretty(&s)?);
            } else {
                println!(
                    "{}: {} solves, {} configurations over {:.1} s{}",
                    file.display(),
                    s.solves,
                    s.configs,
                    s.span_s,
                    if s.cut_short {
                        format!(" (cut short: {})", s.cut_reason.as_deref().unwrap_or("?"))
                    } else {
                        String::new()
                    }
                );
                println!("  statuses {:?}", s.statuses);
                println!(
                    "  solve ms p50 {:.2} p90 {:.2} p99 {:.2} max {:.2}",
                    s.solve_ms[0], s.solve_ms[1], s.solve_ms[2], s.solve_ms[3]
                );
                println!("  min clearance {:.3} m", s.min_clearance_m);
                for (n, b) in &s.data_bits {
                    println!("  data from {n}: {:.3} Mbit", b / 1e6);
                }
                match s.dropped {
                    Some(d) => println!("  dropped records: {d}"),
                    None => println!("  dropped records: unknown (no statistics record)"),
                }
            }
            Ok(true)
        }
        TraceCommand::Replay { file, scheme, set, json } => {
            let t = cldnav::trace::read(&file)?;
            let scheme = scheme.as_deref().map(parse_scheme).transpose()?;
            let mut changes = Vec::new();
            for kv in &set {
                let (k, v) = kv.split_once('=').ok_or_else(|| anyhow!("--set takes NAME=VALUE, got \"{kv}\""))?;
                let v: f64 = v.trim().parse().with_context(|| format!("--set {kv}: not a number"))?;
                let mut probe = cldnav::planner::settings::Weights::default();
                probe.set(k.trim(), v).map_err(|e| anyhow!("--set {kv}: {e}"))?;
                changes.push((k.trim().to_string(), v));
            }
            let report = cldnav::trace::replay::replay(&t, |m| {
                if let Some(s) = scheme {
                    m.scheme = s;
                }
                for (k, v) in &changes {
                    m.weights.set(k, *v).expect("checked above");
                }
            });
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!(
                    "replayed {} records ({} skipped): largest difference {:.3e}, {} status changes",
                    report.replayed, report.skipped, report.max_abs_diff, report.status_changes
                );
                for r in report.records.iter().filter(|r| r.max_abs_diff > 1e-9).take(20) {
                    println!(
                        "  plan {}: max |diff| {:.3e} ({} -> {})",
                        r.plan_sequence, r.max_abs_diff, r.status.0, r.status.1
                    );
                }
            }
            Ok(true)
        }
        TraceCommand::Export { file, out } => {
            let t = cldnav::trace::read(&file)?;
            let (a, b) =
                cldnav::trace::summary::export(&t, &out).with_context(|| format!("writing into {}", out.display()))?;
            println!(
                "wrote {} and {}{}",
                a.display(),
                b.display(),
                if t.cut_short { " (the trace was cut short)" } else { "" }
            );
            Ok(true)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Solve { scenario, scheme, json } => solve(&scenario, scheme.as_deref(), json),
        Command::Daemon { scenario, prefix, scheme, log_level, trace } => {
            daemon(&scenario, &prefix, scheme.as_deref(), &log_level, trace.as_deref())
        }
        Command::Demo { scenario, rate_hz, fast, spin, out, no_trace } => {
            demo(&scenario, rate_hz, fast, spin, &out, !no_trace)
        }
        Command::BenchIpc { rounds, echo, busy } => bench_ipc(rounds, echo.as_deref(), busy),
        Command::Sim { scenario, scheme, out, sweep, trace } => {
            sim(&scenario, &scheme, &out, sweep.as_deref(), trace.as_deref())
        }
        Command::Trace { what } => trace_command(what),
        Command::Bench { trace_overhead: Some(path), repeats } => {
            println!(
                "{}",
                serde_json::to_string_pretty(&cldnav::bench::trace_overhead(&path, repeats.clamp(2, 10)))
                    .expect("serializable")
            );
            Ok(true)
        }
        Command::Bench { repeats, .. } => {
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
