//! `cldnav bench` and its subcommands: replan timing (default), the trace writer's overhead,
//! the IPC round trip, a per-replan profile, solver settings on dumped programs.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{anyhow, Context, Result};
use cldnav::bench::{ipc, profile, replan, solver_settings};
use cldnav::planner::Planner;

use crate::{edge, BenchArgs, BenchCommand, SchemeArg};

/// The arguments that select `bench ipc`: [`ipc::measure`] starts this binary with them (and
/// `--echo`) as the echo process.
pub const IPC_ECHO_ARGS: &[&str] = &["bench", "ipc"];

/// Runs `cldnav bench` or one of its subcommands.
pub fn bench(args: BenchArgs, out: &mut dyn Write) -> Result<bool> {
    match args.what {
        Some(BenchCommand::Ipc { rounds, echo, busy }) => ipc_round_trip(rounds, echo.as_deref(), busy, out),
        Some(BenchCommand::Profile { scenario, scheme, rows, case }) => {
            profile_replans(&scenario, scheme, rows, case, out)
        }
        Some(BenchCommand::SolverSettings { files }) => compare_solver_settings(&files, out),
        None => {
            let report = match args.trace_overhead {
                Some(path) => replan::trace_overhead(&path, args.repeats.clamp(2, 10))?,
                None => {
                    eprintln!("benchmarking (cold replans x{}, one closed-loop run, scaling) ...", args.repeats);
                    replan::report(args.repeats.max(1))
                }
            };
            writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
            Ok(true)
        }
    }
}

fn ipc_round_trip(rounds: usize, echo: Option<&str>, busy: bool, out: &mut dyn Write) -> Result<bool> {
    if let Some(prefix) = echo {
        ipc::echo(prefix, rounds, busy)?;
        return Ok(true);
    }
    let exe = std::env::current_exe().context("locating the cldnav binary")?;
    let event = ipc::measure(&exe, IPC_ECHO_ARGS, rounds.max(1), false)?;
    let busy = ipc::measure(&exe, IPC_ECHO_ARGS, rounds.max(1), true)?;
    writeln!(out, "{}", serde_json::to_string_pretty(&serde_json::json!({ "plan_round_trip": [event, busy] }))?)?;
    Ok(true)
}

fn profile_replans(
    scenario: &str,
    scheme: Option<SchemeArg>,
    rows: usize,
    case: Option<usize>,
    out: &mut dyn Write,
) -> Result<bool> {
    let mut sc = edge::load(scenario)?;
    if let Some(s) = scheme {
        sc.mission.scheme = s.into();
    }
    let mut planner = Planner::new();
    planner.set_program_dump(edge::program_dump_dir());
    let mut replans = profile::profile(&sc, &mut planner);
    if let Some(case) = case {
        let r = replans
            .get(case)
            .ok_or_else(|| anyhow!("no replan {case}: the closed loop has {} replans", replans.len()))?;
        writeln!(out, "{}", serde_json::to_string_pretty(&r.outcome)?)?;
        return Ok(true);
    }
    profile::slowest_first(&mut replans);
    for r in replans.iter().take(rows) {
        writeln!(out, "{}", r.line())?;
    }
    Ok(true)
}

fn compare_solver_settings(files: &[PathBuf], out: &mut dyn Write) -> Result<bool> {
    let programs = files.iter().map(|f| solver_settings::Program::read(f)).collect::<Result<Vec<_>, _>>()?;
    let totals = solver_settings::compare(&programs)?;
    writeln!(out, "{} programs", programs.len())?;
    writeln!(out, "{:18} {:>10} {:>10} {:>10} {:>12}", "variant", "ip iters", "solver ms", "unsolved", "max |dobj|")?;
    for t in &totals {
        writeln!(
            out,
            "{:18} {:10} {:10.1} {:10} {:12.2e}",
            t.name, t.ip_iterations, t.solver_ms, t.unsolved, t.max_objective_change
        )?;
    }
    Ok(true)
}
