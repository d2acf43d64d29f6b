//! `cldnav sim`: closed-loop runs of the schemes (or a sweep of one weight) with a progress bar,
//! the reports written into a directory and the table printed.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use cldnav::planner::scheme::Scheme;
use cldnav::planner::settings::Deadline;
use cldnav::scenario::Scenario;
use cldnav::sim::closed_loop::{self, RunLimits};
use cldnav::sim::report::{self, SchemeRun, SweepRun};
use cldnav::sim::summary::{trajectory, RunSummary};
use cldnav::sim::sweep::SweepSpec;
use indicatif::{ProgressBar, ProgressStyle};

use crate::{edge, SimArgs};

/// Runs the comparison (every scheme, or the one chosen) or, with `--sweep`, one scheme per value
/// of a weight; writes the reports into `--out` and prints the table.
pub fn sim(args: SimArgs, out: &mut dyn Write) -> Result<bool> {
    let mut base = edge::load(&args.scenario)?;
    if let Some(ms) = args.deadline_ms {
        base.mission.settings.set_deadline(Deadline::Millis(ms)).context("--deadline-ms")?;
    }
    let single = args.scheme.single();
    let trace = args.trace.as_deref();
    let sensing = args.perception.sensing();
    let limits = RunLimits {
        prediction: !args.no_prediction,
        wall_clock_deadline: args.deadline_ms.is_some(),
        sensing,
        ..RunLimits::default()
    };
    match args.sweep.as_deref() {
        None => {
            let schemes = single.map_or(Scheme::ALL.to_vec(), |s| vec![s]);
            let mut runs = Vec::with_capacity(schemes.len());
            let several = schemes.len() > 1;
            for s in schemes {
                let mut sc = base.clone();
                sc.mission.scheme = s;
                runs.push(run_with_progress(
                    &sc,
                    &limits,
                    s.name(),
                    trace_path(trace, s.name(), several).as_deref(),
                    &args.trace_flags,
                )?);
            }
            let files = report::write_comparison(&args.out, &base, &runs)?;
            print_written(&files);
            write!(out, "{}", report::comparison_markdown(&base, &runs))?;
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
                let run = run_with_progress(
                    &sc,
                    &limits,
                    &label,
                    trace_path(trace, &label, true).as_deref(),
                    &args.trace_flags,
                )?;
                runs.push(SweepRun { value, run });
            }
            let files = report::write_sweep(&args.out, &base, &spec, scheme, &runs)?;
            print_written(&files);
            write!(out, "{}", report::sweep_markdown(&base, &spec, scheme, &runs))?;
        }
    }
    Ok(true)
}

/// One closed-loop run of the scenario's scheme with a progress bar on stderr (hidden when
/// stderr is not a terminal) and a line when it ends.
fn run_with_progress(
    sc: &Scenario,
    limits: &RunLimits,
    label: &str,
    trace: Option<&Path>,
    trace_flags: &crate::TraceFlags,
) -> Result<SchemeRun> {
    let m = &sc.mission;
    let start = cldnav::model::kinematics::position(&sc.start);
    let total = (start - m.goal()).norm().max(1e-9);
    let bar = ProgressBar::new(100).with_prefix(label.to_string()).with_style(
        ProgressStyle::with_template("{prefix:>16} [{bar:40}] {pos:>3}% {msg}")
            .map_err(|e| anyhow!("progress bar template: {e}"))?
            .progress_chars("=> "),
    );
    let mut step = 0usize;
    let options = trace_flags.options(1 << 16)?;
    let writer = trace.map(|p| cldnav::trace::TraceWriter::create_with(p, &options)).transpose()?;
    let run = closed_loop::run_traced(sc, limits, writer.as_ref(), |rec, _, to_goal| {
        step += 1;
        bar.set_position(((1.0 - to_goal / total).clamp(0.0, 1.0) * 100.0) as u64);
        bar.set_message(format!(
            "step {step}, {:.1} s, {} ({:.0} ms)",
            step as f64 * m.settings.step_s,
            rec.status.name(),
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
