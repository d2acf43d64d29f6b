//! `cldnav trace`: an MCAP trace read back (summary, replay, CSV export).

use std::io::Write;
use std::path::Path;

use anyhow::{anyhow, Context, Result};
use cldnav::planner::scheme::Scheme;
use cldnav::trace::replay::ReplayReport;
use cldnav::trace::summary::{CsvExport, SummaryBuilder};
use cldnav::trace::Trace;

use cldnav::trace::parquet_export::ParquetExport;

use crate::{ExportFormat, TraceCommand};

/// Runs one trace subcommand; `Ok(false)` (exit code 2) for a damaged file, after reporting
/// what reads before the damage (a file merely cut short is not a failure). A directory is read
/// file by file, in time order, as one run.
pub fn trace(what: TraceCommand, out: &mut dyn Write) -> Result<bool> {
    match what {
        TraceCommand::Summary { file, json } => summary(&file, json, out),
        TraceCommand::Replay { file, scheme, set, json } => replay(&file, scheme.map(Into::into), &set, json, out),
        TraceCommand::Export { file, out: dir, format: ExportFormat::Csv, .. } => export(&file, &dir, out),
        TraceCommand::Export { file, out: dir, format: ExportFormat::Parquet, robot } => {
            export_parquet(&file, &dir, robot, out)
        }
    }
}

/// Calls `each` with every file `path` stands for, read; returns whether none was damaged.
fn for_each_file(path: &Path, mut each: impl FnMut(&Path, &Trace) -> Result<()>) -> Result<bool> {
    let paths = cldnav::trace::reader::trace_paths(path)?;
    let several = path.is_dir();
    let mut intact = true;
    for p in &paths {
        let t = if several { cldnav::trace::reader::read_dir_file(p)? } else { cldnav::trace::read(p)? };
        if let Some(d) = t.damage.as_ref().filter(|_| t.damaged()) {
            eprintln!("warning: {} is damaged {d}; only the records before it were used", p.display());
            intact = false;
        }
        each(p, &t)?;
    }
    Ok(intact)
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
}

fn export(path: &Path, dir: &Path, out: &mut dyn Write) -> Result<bool> {
    let mut csv = CsvExport::create(dir).with_context(|| format!("writing into {}", dir.display()))?;
    let mut cut = false;
    let intact = for_each_file(path, |p, t| {
        cut |= t.cut_short;
        csv.add(t, &file_name(p)).with_context(|| format!("writing into {}", dir.display()))
    })?;
    let (a, b) = csv.finish()?;
    writeln!(out, "wrote {} and {}{}", a.display(), b.display(), if cut { " (the trace was cut short)" } else { "" })?;
    Ok(intact)
}

fn export_parquet(path: &Path, dir: &Path, robot: Option<String>, out: &mut dyn Write) -> Result<bool> {
    let mut pq = ParquetExport::new(dir, robot)?;
    let mut cut = false;
    let intact = for_each_file(path, |p, t| {
        cut |= t.cut_short;
        Ok(pq.add(t, &file_name(p))?)
    })?;
    writeln!(
        out,
        "wrote {} solves and {} plan steps into {} Parquet files under {}{}",
        pq.rows.0,
        pq.rows.1,
        pq.written.len(),
        dir.display(),
        if cut { " (the trace was cut short)" } else { "" }
    )?;
    Ok(intact)
}

fn summary(path: &Path, json: bool, out: &mut dyn Write) -> Result<bool> {
    let mut b = SummaryBuilder::default();
    let several = path.is_dir();
    let intact = for_each_file(path, |p, t| {
        b.add(&if several { file_name(p) } else { String::new() }, t);
        Ok(())
    })?;
    let s = b.finish();
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(&s)?)?;
        return Ok(intact);
    }
    writeln!(
        out,
        "{}: {} solves ({} with their plan), {} configurations over {:.1} s{}{}",
        path.display(),
        s.solves,
        s.plans_kept,
        s.configs,
        s.span_s,
        if several { format!(" in {} files", s.files) } else { String::new() },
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
        None => writeln!(out, "  dropped records: unknown (a file without its statistics record)")?,
    }
    Ok(intact)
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

/// Replays the trace, file by file; returns whether every file was intact and every record
/// input the planner takes.
fn replay(path: &Path, scheme: Option<Scheme>, set: &[String], json: bool, out: &mut dyn Write) -> Result<bool> {
    let changes = weight_changes(set)?;
    let mut report = ReplayReport::default();
    let intact = for_each_file(path, |_, t| {
        let change = |m: &mut cldnav::planner::mission::Mission| {
            if let Some(s) = scheme {
                m.scheme = s;
            }
            for (k, v) in &changes {
                // Checked by `weight_changes`: `set` refuses only names and values refused there.
                let _ = m.weights.set(k, *v);
            }
        };
        let changed = scheme.is_some() || !changes.is_empty();
        report.merge(cldnav::trace::replay::replay(t, changed.then_some(&change as &dyn Fn(&mut _))));
        Ok(())
    })?;
    for why in &report.refusals {
        eprintln!("warning: record not replayed: {why}");
    }
    let usable = report.refused == 0;
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
        return Ok(intact && usable);
    }
    writeln!(
        out,
        "replayed {} records ({} skipped, {} refused): {} compared with their recorded plan (largest difference {:.3e}), {} regenerated; {} of {} bit for bit, {} status changes",
        report.replayed,
        report.skipped,
        report.refused,
        report.compared,
        report.max_abs_diff,
        report.regenerated,
        report.exact,
        report.replayed,
        report.status_changes
    )?;
    for r in report.records.iter().filter(|r| !r.exact).take(20) {
        let what = if r.regenerated {
            "regenerated, digest differs".to_string()
        } else {
            format!("max |diff| {:.3e}", r.max_abs_diff)
        };
        writeln!(out, "  plan {}: {what} ({} -> {})", r.plan_sequence, r.status.0, r.status.1)?;
    }
    Ok(intact && usable)
}
