//! `cldnav bench` and its subcommands: replan timing (default), the trace writer's overhead,
//! the IPC round trip, a per-replan profile, solver settings on dumped programs, the perception
//! front's cost per scan.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{anyhow, Context, Result};
use cldnav::bench::{ipc, perception, profile, replan, solver_settings};
use cldnav::planner::settings::Deadline;
use cldnav::planner::Planner;

use cldnav::sim::demo as robot;

use crate::{edge, serve, BenchArgs, BenchCommand, SchemeArg};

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
        Some(BenchCommand::Perception { scenario, max_scans }) => {
            let sc = edge::load(&scenario)?;
            eprintln!("benchmarking perception on {scenario} (the closed loop first, then every scan) ...");
            let report = perception::measure(&sc, max_scans)?;
            writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
            Ok(true)
        }
        None => match args.trace_overhead {
            Some(path) => {
                let report = replan::trace_overhead(&path, args.repeats.clamp(2, 10))?;
                writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
                Ok(true)
            }
            None => replan_report(&args, out),
        },
    }
}

fn replan_report(args: &BenchArgs, out: &mut dyn Write) -> Result<bool> {
    let (names, repeats) = (&args.scenarios, args.repeats);
    let mut scenarios = names.iter().map(|n| Ok((n.clone(), edge::load(n)?))).collect::<Result<Vec<_>>>()?;
    if let Some(ms) = args.deadline_ms {
        for (_, sc) in &mut scenarios {
            sc.mission.settings.set_deadline(Deadline::Millis(ms)).context("--deadline-ms")?;
        }
    }
    eprintln!("benchmarking (closed loop on {}, cold replans x{repeats}, scaling) ...", names.join(" and "));
    let mut report = replan::report(repeats.max(1), &scenarios);
    if let Some(first) = names.first() {
        eprintln!("the daemon loop on {first}: cldnav daemon and a robot in lockstep ...");
        report["daemon_loop"] = daemon_loop(first, args.deadline_ms)?;
    }
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        write_table(&report, out)?;
    }
    Ok(true)
}

/// The robot's latency: `cldnav daemon` on `scenario` as a child process and a simulated robot
/// driving it in lockstep, as fast as plans come, blocking on the plan-ready event (the
/// client's `next_plan`); for every state, from the robot's publish to its plan read. The
/// deadline is the scenario's, or `deadline_ms` set through the control channel.
fn daemon_loop(scenario: &str, deadline_ms: Option<f64>) -> Result<serde_json::Value> {
    let sc = edge::load(scenario)?;
    let prefix = format!("cldnav-bench-loop-{}", std::process::id());
    let dir = std::env::temp_dir().join(&prefix);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut child = serve::spawn_daemon(scenario, &prefix, crate::InitialObstacles::Scenario, &dir, &[])?;
    let settings = robot::RobotSettings {
        rate_hz: 1.0 / sc.mission.settings.step_s,
        fast: true,
        max_steps: 600,
        plan_timeout: std::time::Duration::from_secs(2),
        spin: false,
        duration: None,
        daemon_pid: Some(child.id()),
        sensing: cldnav::sim::closed_loop::Sensing::Truth,
    };
    let mut first_plan = serde_json::Value::Null;
    let mut driven = || -> Result<robot::DemoSummary> {
        let (mut client, first) = robot::first_plan_when_ready(&prefix, sc.start, std::time::Duration::from_secs(20))?;
        first_plan = serde_json::to_value(first)?;
        if let Some(ms) = deadline_ms {
            let request = cldnav_client::set_deadline_request(Some(std::time::Duration::from_secs_f64(ms * 1e-3)));
            client.control(&request, std::time::Duration::from_secs(2)).context("setting the deadline")?;
        }
        Ok(robot::drive(&mut client, &sc, &settings, |_, _, _| {})?)
    };
    let driven = driven();
    let _ = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    let status = child.wait().context("waiting for the daemon")?;
    let summary = driven.with_context(|| format!("the daemon loop (daemon log in {})", dir.display()))?;
    if status.success() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    Ok(serde_json::json!({
        "scenario": scenario,
        "end": format!("{:?}", summary.end),
        "states": summary.states_published,
        "plans": summary.plans_received,
        "state_to_plan_ms": summary.round_trip_ms,
        "solve_ms": summary.solve_ms,
        "overhead_us": summary.overhead_us,
        "first_plan": first_plan,
        "daemon_exit": status.to_string(),
    }))
}

/// The report as a table: one row per workload.
fn write_table(report: &serde_json::Value, out: &mut dyn Write) -> Result<()> {
    let m = &report["machine"];
    writeln!(
        out,
        "measured on {} (family/model/stepping {}), {} CPUs, {} MHz, load {} at start, {} build",
        m["cpu_model"].as_str().unwrap_or("?"),
        m["cpu_id"].as_str().unwrap_or("?"),
        m["cpus"],
        m["mhz"],
        m["load_average_1m"],
        m["profile"].as_str().unwrap_or("?")
    )?;
    writeln!(
        out,
        "{:<34} {:>7} {:>8} {:>8} {:>8} {:>8} {:>7} {:>8} {:>9} {:>9}",
        "workload", "replans", "p50 ms", "p90 ms", "p99 ms", "max ms", "MM its", "repaired", "Clarabel", "deadline"
    )?;
    let mut rows: Vec<(String, &serde_json::Value)> = Vec::new();
    for c in report["closed_loop"].as_array().into_iter().flatten() {
        rows.push((format!("closed loop {} H={}", c["scenario"].as_str().unwrap_or("?"), c["horizon"]), &c["timing"]));
    }
    rows.push((
        format!(
            "cold {} H={}",
            report["cold_replan"]["scenario"].as_str().unwrap_or("?"),
            report["cold_replan"]["horizon"]
        ),
        &report["cold_replan"]["timing"],
    ));
    for h in report["horizon_scaling"].as_array().into_iter().flatten() {
        rows.push((format!("cold, horizon {}", h["horizon"]), &h["timing"]));
    }
    for o in report["obstacle_scaling"].as_array().into_iter().flatten() {
        rows.push((format!("cold, {} boxes near the path", o["obstacles"]), &o["timing"]));
    }
    writeln!(out, "(deadline: replans cut short / overran, at {} ms)", report["cold_replan"]["timing"]["deadline_ms"])?;
    for (name, t) in &rows {
        let f = |k: &str| t[k].as_f64().unwrap_or(f64::NAN);
        writeln!(
            out,
            "{name:<34} {:>7} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>7.2} {:>8} {:>8.0}% {:>4}/{:<4}",
            t["replans"],
            f("p50_ms"),
            f("p90_ms"),
            f("p99_ms"),
            f("max_ms"),
            f("mean_mm_iterations"),
            t["repaired"].as_u64().unwrap_or(0),
            100.0 * f("clarabel_share"),
            t["deadline_cut_short"].as_u64().unwrap_or(0),
            t["deadline_overran"].as_u64().unwrap_or(0)
        )?;
    }
    let l = &report["daemon_loop"];
    if let Some(ms) = l["state_to_plan_ms"].as_array() {
        let q = |i: usize| ms.get(i).and_then(|v| v.as_f64()).unwrap_or(f64::NAN);
        let name = format!("state to plan {} (daemon)", l["scenario"].as_str().unwrap_or("?"));
        writeln!(out, "{name:<34} {:>7} {:>8.2} {:>8.2} {:>8.2} {:>8.2}", l["plans"], q(0), q(1), q(2), q(3))?;
        writeln!(
            out,
            "(the robot's publish to its plan read, cldnav daemon in lockstep; ended {}; its first plan: {:.2} ms, {}, {} MM iterations)",
            l["end"].as_str().unwrap_or("?"),
            l["first_plan"]["solve_ms"].as_f64().unwrap_or(f64::NAN),
            l["first_plan"]["status"].as_str().unwrap_or("?"),
            l["first_plan"]["mm_iterations"]
        )?;
    }
    Ok(())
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
    writeln!(
        out,
        "{:18} {:>10} {:>10} {:>10} {:>11} {:>10} {:>12}",
        "variant", "ip iters", "solver ms", "setup ms", "updated ms", "unsolved", "max |dobj|"
    )?;
    for t in &totals {
        let updated = t.updated_ms.map_or_else(|| "refused".to_string(), |ms| format!("{ms:.1}"));
        writeln!(
            out,
            "{:18} {:10} {:10.1} {:10.1} {:>11} {:10} {:12.2e}",
            t.name, t.ip_iterations, t.solver_ms, t.setup_ms, updated, t.unsolved, t.max_objective_change
        )?;
    }
    Ok(true)
}
