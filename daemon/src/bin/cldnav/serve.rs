//! `cldnav daemon` (the planner served over iceoryx2) and `cldnav demo` (the daemon as a child
//! process and a simulated robot driving with its plans).

use std::io::Write;
use std::path::Path;
use std::process::{Child, ExitStatus};
use std::time::Duration;

use anyhow::{anyhow, Context, Result};
// The demo's simulated robot: every use of the module goes through this one name.
use cldnav::scenario::Scenario;
use cldnav::sim::demo as robot;

use crate::{edge, DaemonArgs, DemoArgs, InitialObstacles, PerceptionArg};

/// Serves until SIGINT or SIGTERM, with the trace (if asked for) finished at shutdown.
pub fn daemon(args: DaemonArgs) -> Result<bool> {
    let log_level = &args.log_level;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .or_else(|_| tracing_subscriber::EnvFilter::try_new(log_level))
        .with_context(|| format!("bad log level \"{log_level}\""))?;
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(ansi).init();
    let mut sc = edge::load(&args.scenario)?;
    if let Some(s) = args.scheme {
        sc.mission.scheme = s.into();
    }
    let settings = cldnav::service::DaemonSettings {
        prefix: args.prefix.clone(),
        program_dump: edge::program_dump_dir(),
        takeover: args.takeover,
        // systemd's readiness protocol (docs/supervision.md): set by a `Type=notify` unit.
        notify_socket: std::env::var("NOTIFY_SOCKET").ok().filter(|s| !s.is_empty()),
        ..Default::default()
    };
    // Claim the prefix before the trace file is created: a refused second daemon must not
    // truncate the running one's trace.
    let claimed = cldnav::service::claim(&settings)?;
    let options = cldnav::trace::TraceOptions {
        robot: Some(args.prefix.clone()),
        live: args.live,
        ..args.trace_flags.options(cldnav::trace::writer::QUEUE)?
    };
    if args.live.is_some() && args.trace.is_none() && args.trace_dir.trace_dir.is_none() {
        return Err(anyhow!("--live serves what the trace records: give --trace FILE or --trace-dir DIR too"));
    }
    let writer = match (&args.trace, &args.trace_dir.trace_dir) {
        (Some(_), Some(_)) => {
            return Err(anyhow!("--trace and --trace-dir exclude each other: one file, or a directory"))
        }
        (Some(path), None) => Some(cldnav::trace::TraceWriter::create_with(path, &options)?),
        (None, Some(dir)) => Some(cldnav::trace::TraceWriter::create_in(dir, &options, &args.trace_dir.rotation()?)?),
        (None, None) => None,
    };
    if let (Some((_, port)), Some(asked)) = (writer.as_ref().and_then(|w| w.live()), args.live) {
        let addr = std::net::SocketAddr::new(asked.ip(), port);
        tracing::info!(url = %format!("ws://{addr}"), "live view for Foxglove");
    }
    let mut tracer = writer.map(cldnav::trace::DaemonTracer::new);
    let initial = match args.initial_obstacles {
        InitialObstacles::Scenario => sc.obstacles,
        InitialObstacles::Static => sc.static_obstacles(),
        InitialObstacles::None => Vec::new(),
    };
    let served = cldnav::service::serve(claimed, sc.mission, initial, &settings, |e| {
        if let Some(t) = tracer.as_mut() {
            t.observe(e);
        }
    });
    if let Some(t) = tracer {
        if let Some((live, _)) = t.writer().live() {
            let n = |c: &std::sync::atomic::AtomicU64| c.load(std::sync::atomic::Ordering::Relaxed);
            tracing::info!(
                solves = n(&live.solves),
                scenes = n(&live.scenes),
                configs = n(&live.configs),
                "live view: messages handed to viewers"
            );
        }
        let stats = t.finish()?;
        tracing::info!(
            written = stats.solves_written,
            plans_kept = stats.plans_kept,
            dropped = stats.solves_dropped,
            bytes = stats.bytes,
            files = stats.files,
            files_removed = stats.files_removed,
            "trace finished"
        );
    }
    served?;
    Ok(true)
}

/// Starts the daemon as a child process, drives the simulated robot to the end, stops the daemon
/// (SIGINT) and prints and writes the summary; `Ok(false)` when the robot did not reach the goal.
pub fn demo(args: DemoArgs, out: &mut dyn Write) -> Result<bool> {
    let sc = edge::load(&args.scenario)?;
    let t0 = sc.mission.settings.step_s;
    let rate_hz = args.rate_hz.unwrap_or(1.0 / t0);
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1000.0) {
        return Err(anyhow!("--rate-hz must be in (0, 1000], got {rate_hz}"));
    }
    if let Some(d) = args.duration.filter(|d| !(d.is_finite() && *d > 0.0 && *d <= 7.0 * 86400.0)) {
        return Err(anyhow!("--duration must be in (0, 604800] seconds, got {d}"));
    }
    let dir = &args.out;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let prefix = format!("cldnav-demo-{}", std::process::id());
    let trace_path = (!args.no_trace && args.trace_dir.trace_dir.is_none()).then(|| dir.join("trace.mcap"));
    // A robot that sees through its lidar tells the daemon every mover itself: the daemon starts
    // from the scenario's static obstacles (or none, unmapped), never from the movers' truth.
    let initial = match args.perception {
        PerceptionArg::Truth => InitialObstacles::Scenario,
        PerceptionArg::Lidar => InitialObstacles::Static,
        PerceptionArg::LidarUnmapped => InitialObstacles::None,
    };
    let mut trace_args = Vec::new();
    if let Some(p) = &trace_path {
        trace_args.extend(["--trace".into(), p.into()]);
    }
    if !args.no_trace {
        args.trace_dir.rotation()?;
        args.trace_flags.options(cldnav::trace::writer::QUEUE)?;
        trace_args.extend(args.trace_dir.to_args());
        trace_args.extend(args.trace_flags.to_args());
        if let Some(a) = args.live {
            trace_args.extend(["--live".into(), a.to_string().into()]);
        }
    }
    let mut child = spawn_daemon(&args.scenario, &prefix, initial, dir, &trace_args)?;
    let result = drive(&sc, &prefix, rate_hz, &args, child.id());
    // SIGINT: the daemon's iceoryx2 signal handling stops its loop and it shuts down cleanly.
    let _ = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    let status = child.wait().context("waiting for the daemon")?;
    let summary = result?;
    let summary_path = dir.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)?)?;
    write_summary(out, &sc, &summary, status)?;
    writeln!(
        out,
        "  wrote {}, {}{}",
        summary_path.display(),
        dir.join("daemon.log").display(),
        match (&trace_path, &args.trace_dir.trace_dir) {
            (Some(p), _) => format!(" and {} (cldnav trace summary {0})", p.display()),
            (None, Some(d)) if !args.no_trace =>
                format!(" and the trace in {} (cldnav trace summary {0})", d.display()),
            _ => String::new(),
        }
    )?;
    Ok(summary.succeeded())
}

/// `cldnav daemon --scenario S --prefix P --initial-obstacles I` with the trace flags `trace`,
/// this binary, logging into DIR/daemon.log.
pub(crate) fn spawn_daemon(
    scenario: &str,
    prefix: &str,
    initial: InitialObstacles,
    dir: &Path,
    trace: &[std::ffi::OsString],
) -> Result<Child> {
    let log_path = dir.join("daemon.log");
    let log = std::fs::File::create(&log_path).with_context(|| format!("creating {}", log_path.display()))?;
    let exe = std::env::current_exe().context("locating the cldnav binary")?;
    eprintln!("starting the daemon (prefix {prefix}, log {})", log_path.display());
    let mut args: Vec<std::ffi::OsString> =
        ["daemon", "--scenario", scenario, "--prefix", prefix, "--initial-obstacles", initial.name()]
            .iter()
            .map(Into::into)
            .collect();
    args.extend(trace.iter().cloned());
    std::process::Command::new(exe)
        .args(&args)
        .stdout(log.try_clone()?)
        .stderr(log)
        .spawn()
        .context("starting the daemon process")
}

/// Connects to the daemon under `prefix` and drives the robot until the demo ends, with a
/// progress line on stderr about once a second.
fn drive(sc: &Scenario, prefix: &str, rate_hz: f64, args: &DemoArgs, daemon_pid: u32) -> Result<robot::DemoSummary> {
    let mut client = robot::connect_when_ready(prefix, sc.start, Duration::from_secs(20)).map_err(|e| anyhow!(e))?;
    let settings = robot::RobotSettings {
        rate_hz,
        fast: args.fast,
        max_steps: (args.duration.unwrap_or(120.0) * rate_hz) as usize + 1,
        plan_timeout: Duration::from_secs(2),
        spin: args.spin,
        duration: args.duration.map(Duration::from_secs_f64),
        daemon_pid: Some(daemon_pid),
        sensing: args.perception.sensing(),
    };
    eprintln!(
        "driving {} at {rate_hz} Hz{}{} ...",
        sc.mission.name,
        if args.fast { " (unpaced)" } else { "" },
        if args.spin { ", polling for plans" } else { "" }
    );
    let every = (rate_hz as usize).max(1);
    robot::drive(&mut client, sc, &settings, |step, left, status| {
        if step % every == 0 {
            eprintln!("  t = {:5.1} s  {:6.2} m to go  last plan {status}", step as f64 / rate_hz, left);
        }
    })
    .map_err(|e| anyhow!(e))
}

/// The demo's summary as text: the end, data, errors, latency percentiles, plan counts.
fn write_summary(out: &mut dyn Write, sc: &Scenario, summary: &robot::DemoSummary, daemon: ExitStatus) -> Result<()> {
    writeln!(
        out,
        "demo on {}: {:?} after {} steps ({:.1} s simulated, {:.1} s wall)",
        sc.mission.name, summary.end, summary.steps, summary.time_s, summary.wall_s
    )?;
    for (name, bits) in &summary.data_bits {
        writeln!(out, "  data from {name}: {:.3} Mbit", bits / 1e6)?;
    }
    for (name, e) in &summary.classification_error {
        writeln!(out, "  classification error of {name}: {e:.4}")?;
    }
    let p = |v: &[f64; 4]| format!("p50 {:.2}  p90 {:.2}  p99 {:.2}  max {:.2}", v[0], v[1], v[2], v[3]);
    writeln!(out, "  solve ms:        {}", p(&summary.solve_ms))?;
    writeln!(out, "  round trip ms:   {}", p(&summary.round_trip_ms))?;
    writeln!(out, "  overhead us:     {}", p(&summary.overhead_us))?;
    writeln!(out, "    wake-up us:    {}", p(&summary.wake_us))?;
    writeln!(out, "    daemon us:     {}", p(&summary.daemon_us))?;
    writeln!(out, "    delivery us:   {}", p(&summary.delivery_us))?;
    writeln!(
        out,
        "  plans {} for {} states ({} skipped by the daemon, {} ticks without a new plan); statuses {:?}",
        summary.plans_received,
        summary.states_published,
        summary.states_skipped_by_daemon,
        summary.ticks_without_new_plan,
        summary.statuses
    )?;
    writeln!(out, "  min clearance {:.3} m; daemon exited with {daemon}", summary.min_clearance_m)?;
    if summary.min_clearance_moving_m.is_finite() {
        writeln!(out, "  min clearance to a mover {:.3} m (between the poses too)", summary.min_clearance_moving_m)?;
    }
    for line in summary.soak_lines() {
        writeln!(out, "{line}")?;
    }
    Ok(())
}
