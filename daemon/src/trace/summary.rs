//! `cldnav trace summary` and `cldnav trace export`: what a trace holds, and its tables as CSV.

use std::io::Write;
use std::path::Path;

use serde::Serialize;

use super::reader::Trace;
use crate::stats::quantile;

/// The summary of a trace.
#[derive(Debug, Clone, Serialize)]
pub struct TraceSummary {
    /// Solve records.
    pub solves: usize,
    /// Configuration records.
    pub configs: usize,
    /// Seconds between the first and the last solve record.
    pub span_s: f64,
    /// Records by status.
    pub statuses: std::collections::BTreeMap<String, usize>,
    /// Solve time, ms: p50, p90, p99, max.
    pub solve_ms: [f64; 4],
    /// Smallest exact clearance over all published plans, metres.
    pub min_clearance_m: f64,
    /// Bits collected per sensor by the last record (the daemon's ledger).
    pub data_bits: Vec<(String, f64)>,
    /// Solve records the writer dropped (from its statistics; unknown in a trace cut short).
    pub dropped: Option<u64>,
    /// Whether the trace ends early.
    pub cut_short: bool,
    /// Why, if it does.
    pub cut_reason: Option<String>,
    /// Whether the file is damaged (not merely cut short); `cut_reason` says where.
    pub damaged: bool,
    /// Byte offset of the record where reading stopped, if it stopped early.
    pub stopped_at_byte: Option<u64>,
}

/// Summarises a trace.
pub fn summarize(t: &Trace) -> TraceSummary {
    let mut statuses = std::collections::BTreeMap::new();
    for r in &t.solves {
        *statuses.entry(r.outcome.status.name().to_string()).or_insert(0) += 1;
    }
    let mut ms: Vec<f64> =
        t.solves.iter().filter(|r| r.state.is_some()).map(|r| r.outcome.diagnostics.solve_ms).collect();
    let span_s = match (t.solves.first(), t.solves.last()) {
        (Some(a), Some(b)) => b.stamp_ns.saturating_sub(a.stamp_ns) as f64 * 1e-9,
        _ => 0.0,
    };
    let names: Vec<String> =
        t.configs.values().next_back().map_or_else(Vec::new, |m| m.sensors.iter().map(|s| s.name.clone()).collect());
    let data_bits = t
        .solves
        .last()
        .map(|r| {
            r.ledger
                .bits_per_sensor
                .iter()
                .enumerate()
                .map(|(i, b)| (names.get(i).cloned().unwrap_or(format!("sensor{i}")), *b))
                .collect()
        })
        .unwrap_or_default();
    TraceSummary {
        solves: t.solves.len(),
        configs: t.configs.len(),
        span_s,
        statuses,
        solve_ms: [quantile(&mut ms, 0.5), quantile(&mut ms, 0.9), quantile(&mut ms, 0.99), quantile(&mut ms, 1.0)],
        min_clearance_m: t
            .solves
            .iter()
            .flat_map(|r| r.outcome.plan.clearance.iter().copied())
            .fold(f64::INFINITY, f64::min),
        data_bits,
        dropped: t.stats.map(|s| s.solves_dropped),
        cut_short: t.cut_short,
        cut_reason: t.cut_reason.clone(),
        damaged: t.damaged(),
        stopped_at_byte: t.damage.as_ref().map(|d| d.offset),
    }
}

/// Writes `dir/solves.csv` (one row per record) and `dir/plan_steps.csv` (one row per plan
/// step); returns the two paths.
pub fn export(t: &Trace, dir: &Path) -> std::io::Result<(std::path::PathBuf, std::path::PathBuf)> {
    std::fs::create_dir_all(dir)?;
    let solves_path = dir.join("solves.csv");
    let steps_path = dir.join("plan_steps.csv");
    let mut s = std::io::BufWriter::new(std::fs::File::create(&solves_path)?);
    writeln!(s, "plan_sequence,state_sequence,stamp_ns,config_version,status,x,y,theta,solve_ms,mm_iterations,c0,c1,c2,c3,speed,smoothness,total,min_clearance_m,seed,progress,detour,blocked_passages")?;
    let mut p = std::io::BufWriter::new(std::fs::File::create(&steps_path)?);
    writeln!(p, "plan_sequence,step,x,y,theta,v,psi,clearance_m")?;
    for r in &t.solves {
        let o = &r.outcome;
        let d = &o.diagnostics;
        let ob = &d.objective;
        let pose = r.state.map_or([f64::NAN; 3], |s| s.pose);
        let min_c = o.plan.clearance.iter().copied().fold(f64::INFINITY, f64::min);
        writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.plan_sequence,
            r.state_sequence,
            r.stamp_ns,
            r.config_version,
            o.status.name(),
            pose[0],
            pose[1],
            pose[2],
            d.solve_ms,
            d.iterations.len(),
            ob.c0,
            ob.c1,
            ob.c2,
            ob.c3,
            ob.speed,
            ob.smoothness,
            ob.total,
            min_c,
            d.seed.name(),
            d.progress.kind().name(),
            d.detour,
            d.blocked_passages
        )?;
        for (h, st) in o.plan.states.iter().enumerate() {
            let u = o.plan.controls.get(h).copied().unwrap_or([f64::NAN; 2]);
            let c = if h == 0 { f64::NAN } else { o.plan.clearance.get(h - 1).copied().unwrap_or(f64::NAN) };
            writeln!(p, "{},{},{},{},{},{},{},{}", r.plan_sequence, h, st[0], st[1], st[2], u[0], u[1], c)?;
        }
    }
    s.flush()?;
    p.flush()?;
    Ok((solves_path, steps_path))
}
