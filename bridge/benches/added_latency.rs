//! The latency the bridge adds, from a real closed loop: the rclpy robot simulator drives
//! `factory` and `factory-traffic` through the bridge and a daemon (inside a network namespace
//! of its own, as in the tests), and the bridge reports, as it stops, the time from each
//! answered odometry's arrival at its DDS reader to the first cmd_vel of the plan answering it,
//! less the daemon's solve (`src/latency.rs`). Prints each run and the median of the runs' p50.
//!
//! Needs the release daemon: `cargo build --release -p cldnav && cargo bench -p cldnav-bridge
//! --bench added_latency [-- --runs N]`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::process::ExitCode;

/// As in the closed-loop test: the scenario's goal, the crate across the way only in the scan.
const TIMEOUT_S: f64 = 90.0;

/// The figures of one run, microseconds.
#[derive(Debug)]
struct Figures {
    p50: f64,
    p99: f64,
    max: f64,
    plans: u64,
}

/// The value written right after `key` in the bridge's stop line.
fn after<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let rest = &line[line.find(key)? + key.len()..];
    rest.split([' ', ',']).next()
}

fn figures(line: &str) -> Option<Figures> {
    Some(Figures {
        p50: after(line, "p50 ")?.parse().ok()?,
        p99: after(line, "p99 ")?.parse().ok()?,
        max: after(line, "max ")?.parse().ok()?,
        plans: after(line, " over ")?.parse().ok()?,
    })
}

fn runs_wanted() -> Result<usize, String> {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    match args.as_slice() {
        [] => Ok(3),
        [flag, n] if flag == "--runs" => n.parse().ok().filter(|&n| n > 0).ok_or(format!("--runs {n}: not a count")),
        other => Err(format!("usage: added_latency [--runs N]; got {other:?}")),
    }
}

fn main() -> ExitCode {
    let runs = match runs_wanted() {
        Ok(n) => n,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let mut p50s = Vec::new();
    let mut failed = 0;
    for k in 0..runs {
        for name in ["factory", "factory-traffic"] {
            let run = common::closed_loop::run(
                "bench-added-latency",
                name,
                common::closed_loop::scenario_goal(name),
                1,
                TIMEOUT_S,
            );
            let reached = run.result["reached"] == true && run.result["contact"] == false;
            match run.bridge_stop_line().as_deref().and_then(figures) {
                Some(f) if reached => {
                    let parts = run.bridge_stop_line().and_then(|l| {
                        l.split_once("p50 of its parts: ")
                            .map(|(_, p)| p.split(" plans=").next().unwrap_or(p).to_string())
                    });
                    println!(
                        "run {} {name}: added latency p50 {:.0} us, p99 {:.0} us, max {:.0} us over {} plans; p50 of its parts: {}",
                        k + 1,
                        f.p50,
                        f.p99,
                        f.max,
                        f.plans,
                        parts.unwrap_or_default()
                    );
                    p50s.push(f.p50);
                }
                _ => {
                    failed += 1;
                    println!("run {} {name}: no figures (goal reached: {reached})\n{}", k + 1, run.logs());
                }
            }
        }
    }
    p50s.sort_by(f64::total_cmp);
    match p50s.get(p50s.len() / 2) {
        Some(m) => println!("median p50 over {} runs: {m:.0} us", p50s.len()),
        None => println!("no run gave figures"),
    }
    if failed > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
