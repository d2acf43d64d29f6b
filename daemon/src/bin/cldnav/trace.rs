//! `cldnav trace`: an MCAP trace read back (summary, replay, CSV export).

use std::io::Write;
use std::path::Path;

use anyhow::{anyhow, Context, Result};
use cldnav::planner::scheme::Scheme;
use cldnav::trace::Trace;

use crate::TraceCommand;

/// Runs one trace subcommand; `Ok(false)` (exit code 2) for a damaged file, after reporting
/// what reads before the damage (a file merely cut short is not a failure).
pub fn trace(what: TraceCommand, out: &mut dyn Write) -> Result<bool> {
    let mut all_usable = true;
    let t = match what {
        TraceCommand::Summary { file, json } => summary(&file, json, out)?,
        TraceCommand::Replay { file, scheme, set, json } => {
            let (t, usable) = replay(&file, scheme.map(Into::into), &set, json, out)?;
            all_usable = usable;
            t
        }
        TraceCommand::Export { file, out: dir } => {
            let t = cldnav::trace::read(&file)?;
            let (a, b) =
                cldnav::trace::summary::export(&t, &dir).with_context(|| format!("writing into {}", dir.display()))?;
            writeln!(
                out,
                "wrote {} and {}{}",
                a.display(),
                b.display(),
                if t.cut_short { " (the trace was cut short)" } else { "" }
            )?;
            t
        }
    };
    if let Some(d) = t.damage.as_ref().filter(|_| t.damaged()) {
        eprintln!("warning: the trace is damaged {d}; only the records before it were used");
    }
    Ok(!t.damaged() && all_usable)
}

fn summary(file: &Path, json: bool, out: &mut dyn Write) -> Result<Trace> {
    let t = cldnav::trace::read(file)?;
    let s = cldnav::trace::summary::summarize(&t);
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(&s)?)?;
        return Ok(t);
    }
    writeln!(
        out,
        "{}: {} solves, {} configurations over {:.1} s{}",
        file.display(),
        s.solves,
        s.configs,
        s.span_s,
        if s.cut_short { format!(" (cut short: {})", s.cut_reason.as_deref().unwrap_or("?")) } else { String::new() }
    )?;
    writeln!(out, "  statuses {:?}", s.statuses)?;
    writeln!(
        out,
        "  solve ms p50 {:.2} p90 {:.2} p99 {:.2} max {:.2}",
        s.solve_ms[0], s.solve_ms[1], s.solve_ms[2], s.solve_ms[3]
    )?;
    writeln!(out, "  min clearance {:.3} m", s.min_clearance_m)?;
    for (n, b) in &s.data_bits {
        writeln!(out, "  data from {n}: {:.3} Mbit", b / 1e6)?;
    }
    match s.dropped {
        Some(d) => writeln!(out, "  dropped records: {d}")?,
        None => writeln!(out, "  dropped records: unknown (no statistics record)")?,
    }
    Ok(t)
}

/// `--set NAME=VALUE` arguments, each checked against the weights' names and bounds.
fn weight_changes(set: &[String]) -> Result<Vec<(String, f64)>> {
    let mut changes = Vec::new();
    for kv in set {
        let (k, v) = kv.split_once('=').ok_or_else(|| anyhow!("--set takes NAME=VALUE, got \"{kv}\""))?;
        let v: f64 = v.trim().parse().with_context(|| format!("--set {kv}: not a number"))?;
        let mut probe = cldnav::planner::settings::Weights::default();
        probe.set(k.trim(), v).map_err(|e| anyhow!("--set {kv}: {e}"))?;
        changes.push((k.trim().to_string(), v));
    }
    Ok(changes)
}

/// Replays the trace; also returns whether every record was input the planner takes.
fn replay(
    file: &Path,
    scheme: Option<Scheme>,
    set: &[String],
    json: bool,
    out: &mut dyn Write,
) -> Result<(Trace, bool)> {
    let t = cldnav::trace::read(file)?;
    let changes = weight_changes(set)?;
    let report = cldnav::trace::replay::replay(&t, |m| {
        if let Some(s) = scheme {
            m.scheme = s;
        }
        for (k, v) in &changes {
            // Checked by `weight_changes`: `set` refuses only names and values refused there.
            let _ = m.weights.set(k, *v);
        }
    });
    for why in &report.refusals {
        eprintln!("warning: record not replayed: {why}");
    }
    let usable = report.refused == 0;
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
        return Ok((t, usable));
    }
    writeln!(
        out,
        "replayed {} records ({} skipped, {} refused): largest difference {:.3e}, {} status changes",
        report.replayed, report.skipped, report.refused, report.max_abs_diff, report.status_changes
    )?;
    for r in report.records.iter().filter(|r| r.max_abs_diff > 1e-9).take(20) {
        writeln!(
            out,
            "  plan {}: max |diff| {:.3e} ({} -> {})",
            r.plan_sequence, r.max_abs_diff, r.status.0, r.status.1
        )?;
    }
    Ok((t, usable))
}
