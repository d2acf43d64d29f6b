//! The `cldnav` command-line tool: the clap types and the dispatch. Each command family lives in
//! a file of its own (solve, sim, serve: daemon and demo, trace, fit, bench), each command a few
//! lines calling the library; `edge.rs` holds what touches the outside (stdout, files, the
//! environment).

use std::ffi::OsStr;
use std::io::Write;
use std::marker::PhantomData;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::builder::{PossibleValue, TypedValueParser};
use clap::{Args, Parser, Subcommand, ValueEnum};
use cldnav::planner::scheme::Scheme;
use trace_flags::{TraceDirFlags, TraceFlags};

mod bench;
mod campaign;
mod edge;
mod fit;
mod schema;
mod serve;
mod sim;
mod solve;
mod trace;
mod trace_flags;

#[derive(Parser)]
#[command(name = "cldnav", version, about = "Communication-and-learning dual-driven navigation planner")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// One replan from the scenario's start state.
    Solve(SolveArgs),
    /// Run the planner daemon over iceoryx2 shared memory until SIGINT or SIGTERM.
    Daemon(DaemonArgs),
    /// Start the daemon on a scenario and a simulated robot as a separate process that drives
    /// with its plans through shared memory; prints progress and a summary.
    Demo(DemoArgs),
    /// Closed-loop runs of the schemes on a scenario: tables, figures and the paper's
    /// statements checked (DIR/summary.json, summary.md, trajectories.svg/.png, data.png,
    /// errors.png); with --sweep, one scheme's run repeated per value of a weight (DIR/sweep.*).
    Sim(SimArgs),
    /// Every scheme on random timed traffic (docs/moving-obstacles.md): the scenes written as
    /// scenario files (DIR/scenes), every contact judged in hindsight, the runs in
    /// DIR/campaign.json and the table per class and scheme in DIR/campaign.md.
    Campaign(CampaignArgs),
    /// Replan timing with the machine it ran on: closed loop on factory (or the scenarios given,
    /// side by side), the cold replan and its growth with the horizon and the obstacles; a table,
    /// or with --json the whole report (percentiles, MM iterations, Clarabel's share, deadline
    /// hits, program sizes); subcommands for the IPC round trip, a per-replan profile and solver
    /// settings. Build with --release.
    Bench(BenchArgs),
    /// Read an MCAP trace back: summary, replay, CSV export.
    Trace {
        #[command(subcommand)]
        what: TraceCommand,
    },
    /// Models from data (docs/fitting.md): fit channel or learning models, draw regions,
    /// generate synthetic samples.
    Fit {
        #[command(subcommand)]
        what: FitCommand,
    },
    /// The wire layout for other languages: `layout --json`, the C header.
    Schema {
        #[command(subcommand)]
        what: schema::SchemaCommand,
    },
}

/// A scheme on the command line (the planner's [`Scheme`], by its command-line name).
#[derive(Clone, Copy, ValueEnum)]
enum SchemeArg {
    Cld,
    RdaCommu,
    Rda,
    Obca,
    PmmCommu,
}

impl From<SchemeArg> for Scheme {
    fn from(s: SchemeArg) -> Self {
        match s {
            SchemeArg::Cld => Scheme::Cld,
            SchemeArg::RdaCommu => Scheme::RdaCommu,
            SchemeArg::Rda => Scheme::Rda,
            SchemeArg::Obca => Scheme::Obca,
            SchemeArg::PmmCommu => Scheme::PmmCommu,
        }
    }
}

/// `sim --scheme`: one scheme, or all of them.
#[derive(Clone, Copy, ValueEnum)]
enum SimScheme {
    All,
    Cld,
    RdaCommu,
    Rda,
    Obca,
    PmmCommu,
}

impl SimScheme {
    /// The one scheme chosen, or None for all.
    fn single(self) -> Option<Scheme> {
        let one = match self {
            SimScheme::All => return None,
            SimScheme::Cld => SchemeArg::Cld,
            SimScheme::RdaCommu => SchemeArg::RdaCommu,
            SimScheme::Rda => SchemeArg::Rda,
            SimScheme::Obca => SchemeArg::Obca,
            SimScheme::PmmCommu => SchemeArg::PmmCommu,
        };
        Some(one.into())
    }
}

/// Parses a scheme enum like clap's own enum parser (same possible values in --help), but
/// refuses an unknown name with "unknown scheme" and the list, as the tool always has.
struct SchemeParser<E>(PhantomData<E>);

impl<E> SchemeParser<E> {
    fn new() -> Self {
        Self(PhantomData)
    }
}

impl<E> Clone for SchemeParser<E> {
    fn clone(&self) -> Self {
        Self::new()
    }
}

impl<E: ValueEnum + Clone + Send + Sync + 'static> TypedValueParser for SchemeParser<E> {
    type Value = E;

    fn parse_ref(&self, cmd: &clap::Command, _: Option<&clap::Arg>, value: &OsStr) -> Result<E, clap::Error> {
        let text = value.to_string_lossy();
        E::from_str(&text, false).map_err(|_| {
            let names: Vec<String> =
                E::value_variants().iter().filter_map(|v| v.to_possible_value()).map(|p| p.get_name().into()).collect();
            let message = format!("unknown scheme \"{text}\" (expected {})\n", names.join(", "));
            clap::Error::raw(clap::error::ErrorKind::InvalidValue, message).with_cmd(cmd)
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(E::value_variants().iter().filter_map(|v| v.to_possible_value())))
    }
}

#[derive(Args)]
struct SolveArgs {
    /// A scenario file, or the name of a built-in scenario (factory, warehouse, factory-traffic).
    #[arg(long, default_value = "factory")]
    scenario: String,
    /// Scheme (default: the scenario's).
    #[arg(long, value_parser = SchemeParser::<SchemeArg>::new())]
    scheme: Option<SchemeArg>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct DaemonArgs {
    /// A scenario file, or the name of a built-in scenario (factory, warehouse, factory-traffic).
    #[arg(long, default_value = "factory")]
    scenario: String,
    /// Prefix of the service names.
    #[arg(long, default_value = cldnav::service::DEFAULT_PREFIX)]
    prefix: String,
    /// Scheme (default: the scenario's).
    #[arg(long, value_parser = SchemeParser::<SchemeArg>::new())]
    scheme: Option<SchemeArg>,
    /// Log level (error, warn, info, debug, trace); RUST_LOG overrides it.
    #[arg(long, default_value = "info")]
    log_level: String,
    /// Record every solve into this MCAP file (flushed and indexed at shutdown).
    #[arg(long)]
    trace: Option<PathBuf>,
    /// If another daemon serves the prefix, stop it (SIGTERM; SIGKILL after 10 s) and serve in
    /// its place; without it the daemon refuses to start and names the running one.
    #[arg(long)]
    takeover: bool,
    #[command(flatten)]
    trace_dir: TraceDirFlags,
    #[command(flatten)]
    trace_flags: TraceFlags,
    /// Serve the trace's scene, solve and configuration channels to Foxglove over its WebSocket
    /// protocol on this address while the daemon runs (`--live` alone: 127.0.0.1:8765; port 0
    /// picks a free one, logged); needs --trace or --trace-dir.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = cldnav::trace::live_view::DEFAULT_ADDR)]
    live: Option<std::net::SocketAddr>,
    /// What the daemon plans around until the first obstacle sample arrives: the scenario's
    /// obstacles, only its static ones (its movers are perception's to report), or none.
    #[arg(long, value_enum, default_value = "scenario")]
    initial_obstacles: InitialObstacles,
}

/// `daemon --initial-obstacles`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum InitialObstacles {
    /// Every obstacle of the scenario, movers at their time-0 poses (standing).
    Scenario,
    /// The scenario's static obstacles.
    Static,
    /// None.
    None,
}

impl InitialObstacles {
    /// The flag's value.
    fn name(self) -> &'static str {
        match self {
            InitialObstacles::Scenario => "scenario",
            InitialObstacles::Static => "static",
            InitialObstacles::None => "none",
        }
    }
}

#[derive(Args)]
struct DemoArgs {
    /// A scenario file, or the name of a built-in scenario (factory, warehouse, factory-traffic).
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
    out: PathBuf,
    /// Do not record the MCAP trace (it is on by default: DIR/trace.mcap, or --trace-dir).
    #[arg(long)]
    no_trace: bool,
    /// Soak mode: drive laps of the mission (back to the start at the goal) for this many
    /// seconds of wall time; the summary adds both processes' memory, skipped states and the
    /// largest gap between plans (e.g. --rate-hz 50 --duration 600).
    #[arg(long, value_name = "SECONDS")]
    duration: Option<f64>,
    #[command(flatten)]
    trace_dir: TraceDirFlags,
    #[command(flatten)]
    trace_flags: TraceFlags,
    /// The daemon's live view for Foxglove on this address (`--live` alone: 127.0.0.1:8765).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = cldnav::trace::live_view::DEFAULT_ADDR)]
    live: Option<std::net::SocketAddr>,
    /// Where the obstacles the robot publishes come from: `truth` (true shapes and reported
    /// motions), `lidar` (the static map plus what the perception crate makes of the
    /// scenario's simulated lidar's scans) or `lidar-unmapped` (the scans only).
    #[arg(long, value_enum, default_value = "truth")]
    perception: PerceptionArg,
}

/// `sim --perception` and `demo --perception`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum PerceptionArg {
    /// True shapes and reported motions.
    Truth,
    /// The scenario's simulated lidar (`[robot.lidar]`) through the perception crate, the
    /// scenario's static obstacles its map.
    Lidar,
    /// The same without a map: walls and racks too are what perception makes of the scan.
    LidarUnmapped,
}

impl PerceptionArg {
    /// Where the planner's obstacles come from.
    fn sensing(self) -> cldnav::sim::closed_loop::Sensing {
        use cldnav::sim::closed_loop::Sensing;
        match self {
            PerceptionArg::Truth => Sensing::Truth,
            PerceptionArg::Lidar => Sensing::Lidar { mapped: true },
            PerceptionArg::LidarUnmapped => Sensing::Lidar { mapped: false },
        }
    }
}

#[derive(Args)]
struct SimArgs {
    /// A scenario file, or the name of a built-in scenario (factory, warehouse, factory-traffic).
    #[arg(long, default_value = "factory")]
    scenario: String,
    /// Tell the planner nothing about how the obstacles move: every obstacle static at its
    /// current pose, while the simulated world still moves them.
    #[arg(long)]
    no_prediction: bool,
    /// Where the planner's obstacles come from: `truth` (true shapes and reported motions),
    /// `lidar` (the static map plus what the perception crate makes of the scans of the
    /// scenario's simulated lidar, `[robot.lidar]`; docs/perception.md) or `lidar-unmapped` (the
    /// scans only).
    #[arg(long, value_enum, default_value = "truth")]
    perception: PerceptionArg,
    /// Keep a wall-clock deadline of this many ms per replan, as the daemon would (the runs then
    /// depend on this machine's speed and load). Default: no deadline, the runs in simulated
    /// time the same everywhere.
    #[arg(long)]
    deadline_ms: Option<f64>,
    /// Scheme, or all. With --sweep, the scheme swept (all means cld).
    #[arg(long, default_value = "all", value_parser = SchemeParser::<SimScheme>::new())]
    scheme: SimScheme,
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
    #[command(flatten)]
    trace_flags: TraceFlags,
}

#[derive(Args)]
struct CampaignArgs {
    /// Scenes per class.
    #[arg(long, default_value_t = 50)]
    seeds: u64,
    /// The first scene's seed (the scenes are seeds FIRST .. FIRST + SEEDS).
    #[arg(long, default_value_t = 0)]
    first_seed: u64,
    /// Traffic classes, comma-separated: crossing, shuttle, delayed, head-on, mixed (default all).
    #[arg(long, value_delimiter = ',')]
    classes: Vec<String>,
    /// Scheme, or all.
    #[arg(long, default_value = "all", value_parser = SchemeParser::<SimScheme>::new())]
    scheme: SimScheme,
    /// Runs at once (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Directory to write into (created if needed).
    #[arg(long, default_value = "out/campaign")]
    out: PathBuf,
    /// Tell the planner nothing about how the obstacles move.
    #[arg(long)]
    no_prediction: bool,
}

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
struct BenchArgs {
    /// Repetitions of each cold replan.
    #[arg(long, default_value_t = 30)]
    repeats: usize,
    /// Scenario of the closed-loop workload (a file or a built-in name); repeat it to time
    /// several side by side, their replans alternating. The first is also the cold replan's.
    #[arg(long = "scenario", default_value = "factory")]
    scenarios: Vec<String>,
    /// Print the whole report as JSON (machine, percentiles, MM iterations, Clarabel's share,
    /// deadline hits) instead of the table.
    #[arg(long)]
    json: bool,
    /// Replan deadline of every workload, ms (default: each scenario's own, half of T0 unless
    /// it sets `planner.deadline_ms`).
    #[arg(long)]
    deadline_ms: Option<f64>,
    /// Instead: the solve loop with and without the trace writer, side by side, writing the
    /// trace to this file.
    #[arg(long)]
    trace_overhead: Option<PathBuf>,
    #[command(subcommand)]
    what: Option<BenchCommand>,
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Round trip of the plan type between two processes over iceoryx2 (event-woken and
    /// busy-polling), printed as JSON.
    Ipc {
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
    /// Every replan of a closed-loop run re-solved from its recorded warm start, with its MM
    /// iterations, slowest first (CLDNAV_DUMP_PROGRAMS=DIR also dumps every program solved).
    Profile {
        /// A scenario file, or the name of a built-in scenario.
        #[arg(long, default_value = "factory")]
        scenario: String,
        /// Scheme (default: the scenario's).
        #[arg(long, value_parser = SchemeParser::<SchemeArg>::new())]
        scheme: Option<SchemeArg>,
        /// Rows to print.
        #[arg(long, default_value_t = 25)]
        rows: usize,
        /// Instead of the table: replan CASE's whole outcome as JSON (0 is the first replan).
        #[arg(long)]
        case: Option<usize>,
    },
    /// The perception front's cost per scan of the scenario's lidar along its closed loop,
    /// with the static map and without it, alternated scan by scan; printed as JSON.
    Perception {
        /// A scenario file, or the name of a built-in scenario.
        #[arg(long, default_value = "factory-traffic")]
        scenario: String,
        /// Most scans to time.
        #[arg(long, default_value_t = 10_000)]
        max_scans: usize,
    },
    /// Re-solve dumped programs (CLDNAV_DUMP_PROGRAMS) under Clarabel setting variants: IP
    /// iterations, solver time, unsolved programs, largest change of the optimal value.
    SolverSettings {
        /// Program files in Clarabel's JSON format.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

#[derive(Subcommand)]
enum TraceCommand {
    /// Counts, time span, statuses, solve-time percentiles, clearance, data, drops.
    Summary {
        /// The trace: a file, or a --trace-dir directory (its files in time order, as one run).
        file: PathBuf,
        /// One JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Re-solve every record with the recorded configuration (or a changed one) and report how
    /// far the new plans are from the recorded ones.
    Replay {
        /// The trace: a file, or a --trace-dir directory (its files in time order, as one run).
        file: PathBuf,
        /// Plan with this scheme instead.
        #[arg(long, value_parser = SchemeParser::<SchemeArg>::new())]
        scheme: Option<SchemeArg>,
        /// Change a weight, e.g. --set alpha1=0.5 (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// One JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Write DIR/solves.csv and DIR/plan_steps.csv.
    Export {
        /// The trace: a file, or a --trace-dir directory (its files in time order, as one run).
        file: PathBuf,
        /// Directory to write.
        #[arg(long)]
        out: PathBuf,
        /// `csv`: DIR/solves.csv and DIR/plan_steps.csv. `parquet`: DIR/solves/ and
        /// DIR/plan_steps/, partitioned robot=<id>/date=<yyyy-mm-dd>/ (zstd).
        #[arg(long, value_enum, default_value = "csv")]
        format: ExportFormat,
        /// The robot's id in the Parquet tables (default: the one each trace records, the
        /// daemon's prefix, or "unknown").
        #[arg(long)]
        robot: Option<String>,
    },
}

/// `trace export --format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ExportFormat {
    /// Two CSV files.
    Csv,
    /// Two Parquet tables, partitioned Hive-style.
    Parquet,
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
        samples: PathBuf,
        /// Write a copy of the scenario with the fitted parameters here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Learning curves Psi = a n^-b per model from classification results.
    Learning {
        /// CSV with columns model, samples, error.
        #[arg(long)]
        results: PathBuf,
        /// The scenario to copy with the fitted (a, b) (needs --out).
        #[arg(long, requires = "out")]
        scenario: Option<String>,
        /// Write the copy here (needs --scenario).
        #[arg(long, requires = "scenario")]
        out: Option<PathBuf>,
    },
    /// Draw each sensor's LoS/NLoS regions (the scenario's, or derived from the obstacles) as SVG.
    Regions {
        /// A scenario file, or the name of a built-in scenario.
        #[arg(long)]
        scenario: String,
        /// The SVG file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write synthetic received-power samples with log-normal shadowing.
    GenSamples(GenSamplesArgs),
}

#[derive(Args)]
struct GenSamplesArgs {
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
    out: PathBuf,
    /// Seed of the generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Runs one command; `Ok(false)` is a command that ran but reports failure (exit code 2).
fn dispatch(command: Command, out: &mut dyn Write) -> anyhow::Result<bool> {
    match command {
        Command::Solve(args) => solve::solve(args, out),
        Command::Daemon(args) => serve::daemon(args),
        Command::Demo(args) => serve::demo(args, out),
        Command::Sim(args) => sim::sim(args, out),
        Command::Campaign(args) => campaign::campaign(args, out),
        Command::Bench(args) => bench::bench(args, out),
        Command::Trace { what } => trace::trace(what, out),
        Command::Fit { what } => fit::fit(what, out),
        Command::Schema { what } => schema::schema(what, out),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let mut out = edge::stdout();
    let result = dispatch(cli.command, &mut out).and_then(|ok| edge::flush(&mut out).map(|()| ok));
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(2),
        Err(e) if edge::is_broken_pipe(&e) => ExitCode::from(edge::BROKEN_PIPE_EXIT),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The command-line names are the planner's own (`Scheme::name`, which traces also use).
    #[test]
    fn scheme_names_match_the_planner() {
        for arg in SchemeArg::value_variants() {
            let name = arg.to_possible_value().map(|p| p.get_name().to_string());
            assert_eq!(name.as_deref(), Some(Scheme::from(*arg).name()));
        }
        for arg in SimScheme::value_variants() {
            let name = arg.to_possible_value().map(|p| p.get_name().to_string());
            assert_eq!(name.as_deref(), Some(arg.single().map_or("all", Scheme::name)));
        }
        Cli::command_for_tests().debug_assert();
    }

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("cldnav").chain(args.iter().copied()))
    }

    #[test]
    fn an_unknown_scheme_is_refused_by_name() {
        for args in [&["solve", "--scheme", "teleport"][..], &["sim", "--out", "x", "--scheme", "teleport"]] {
            let err = parse(args).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(err.contains("unknown scheme \"teleport\""), "{args:?}: {err}");
        }
        assert!(matches!(
            parse(&["sim", "--out", "x"]),
            Ok(Cli { command: Command::Sim(SimArgs { scheme: SimScheme::All, .. }) })
        ));
    }

    /// `bench` alone is the replan report; the echo process's command line (`bench::IPC_ECHO_ARGS`
    /// and what `ipc::measure` appends) parses.
    #[test]
    fn bench_parses_with_and_without_a_subcommand() {
        assert!(matches!(
            parse(&["bench"]),
            Ok(Cli { command: Command::Bench(BenchArgs { what: None, repeats: 30, .. }) })
        ));
        let echo: Vec<&str> =
            bench::IPC_ECHO_ARGS.iter().copied().chain(["--echo", "p", "--rounds", "52", "--busy"]).collect();
        let echo = parse(&echo);
        assert!(
            matches!(
                &echo,
                Ok(Cli {
                    command: Command::Bench(BenchArgs {
                        what: Some(BenchCommand::Ipc { rounds: 52, busy: true, .. }),
                        ..
                    })
                })
            ),
            "{:?}",
            echo.err()
        );
        assert!(parse(&["fit", "regions", "--scenario", "factory", "--out", "r.svg"]).is_ok());
        assert!(parse(&["regions", "--scenario", "factory", "--out", "r.svg"]).is_err());
    }

    impl Cli {
        fn command_for_tests() -> clap::Command {
            <Cli as clap::CommandFactory>::command()
        }
    }
}
