//! Writing a comparison or a weight sweep to a directory: JSON and Markdown tables, the
//! statements of the paper that the numbers support or contradict, and the figures.
//!
//! A comparison writes `summary.json`, `summary.md`, `trajectories.svg`, `trajectories.png`,
//! `data.png` and `errors.png`; a sweep writes `sweep.json`, `sweep.md`, `sweep.png`,
//! `sweep-trajectories.svg` and `sweep-trajectories.png`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;
use thiserror::Error;

use super::figures::{self, Bars, FigureError, Lines, Panel, Scene};
use super::learning_report::learning_markdown;
use super::summary::RunSummary;
use super::sweep::SweepSpec;
use crate::model::channel::Sensor;
use crate::model::kinematics::State;
use crate::planner::scheme::Scheme;
use crate::scenario::Scenario;

/// Why a report could not be written.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A file or the directory could not be written.
    #[error("cannot write {path}")]
    Io {
        /// The path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Figure(#[from] FigureError),
}

/// One scheme's closed-loop run: its summary and the driven states.
#[derive(Debug, Clone)]
pub struct SchemeRun {
    /// The numbers.
    pub summary: RunSummary,
    /// The start and the state after every step.
    pub trajectory: Vec<State>,
}

/// One statement of the paper checked against the measured numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    /// The statement.
    pub claim: String,
    /// Whether the numbers support it on this scenario.
    pub holds: bool,
    /// The numbers it rests on.
    pub measured: String,
}

fn mbit(bits: f64) -> f64 {
    bits / 1e6
}

/// `100 (a - b) / b`.
fn percent(a: f64, b: f64) -> f64 {
    100.0 * (a - b) / b
}

/// The paper's statements that the schemes present in `runs` allow to check: shape-accurate
/// schemes never collide, CLD reaches the goal, PMM+Commu gets stuck or detours (path at least
/// 10 % longer than RDA's), CLD collects more data than RDA and OBCA and lowers the models' mean
/// and each model's classification error below RDA's, and the communication terms bend the path
/// away from the reference (tracking RMSE RDA < RDA+Commu < CLD).
pub fn findings(runs: &[RunSummary]) -> Vec<Finding> {
    let get = |s: Scheme| runs.iter().find(|r| r.scheme == s.name());
    let mut out = Vec::new();
    let accurate: Vec<&RunSummary> =
        [Scheme::Obca, Scheme::Rda, Scheme::RdaCommu, Scheme::Cld].into_iter().filter_map(get).collect();
    if !accurate.is_empty() {
        out.push(no_collisions(&accurate));
    }
    if let Some(cld) = get(Scheme::Cld) {
        out.push(Finding {
            claim: "CLD reaches the goal".into(),
            holds: cld.reached_goal,
            measured: format!("ended by {:?} after {:.1} s", cld.end_reason, cld.time_s),
        });
    }
    if let (Some(pmm), Some(rda)) = (get(Scheme::PmmCommu), get(Scheme::Rda)) {
        out.push(Finding {
            claim: "PMM+Commu's point-mass margins get it stuck or force a long detour".into(),
            holds: !pmm.reached_goal || pmm.path_length_m > 1.1 * rda.path_length_m,
            measured: format!(
                "PMM+Commu ended by {:?} after {:.1} m ({:.1} s); RDA drove {:.1} m",
                pmm.end_reason, pmm.path_length_m, pmm.time_s, rda.path_length_m
            ),
        });
    }
    if let Some(cld) = get(Scheme::Cld) {
        for other in [Scheme::Rda, Scheme::Obca].into_iter().filter_map(get) {
            out.push(more_data(cld, other));
        }
        if let Some(rda) = get(Scheme::Rda) {
            out.extend(lower_errors(cld, rda));
        }
    }
    if let (Some(rda), Some(commu), Some(cld)) = (get(Scheme::Rda), get(Scheme::RdaCommu), get(Scheme::Cld)) {
        out.push(Finding {
            claim: "RDA+Commu bends away from the reference towards the sensors, CLD further \
                    (tracking RMSE RDA < RDA+Commu < CLD)"
                .into(),
            holds: rda.tracking_rmse_m < commu.tracking_rmse_m && commu.tracking_rmse_m < cld.tracking_rmse_m,
            measured: format!(
                "tracking RMSE RDA {:.3} m, RDA+Commu {:.3} m, CLD {:.3} m",
                rda.tracking_rmse_m, commu.tracking_rmse_m, cld.tracking_rmse_m
            ),
        });
    }
    out
}

/// The shape-accurate schemes present never collide.
fn no_collisions(accurate: &[&RunSummary]) -> Finding {
    Finding {
        claim: "the shape-accurate schemes (OBCA, RDA, RDA+Commu, CLD) never collide".into(),
        holds: accurate.iter().all(|r| r.collisions == 0),
        measured: accurate
            .iter()
            .map(|r| format!("{}: {} collisions, min clearance {:.3} m", r.scheme, r.collisions, r.min_clearance_m))
            .collect::<Vec<_>>()
            .join("; "),
    }
}

/// CLD collects more data in total than `other`.
fn more_data(cld: &RunSummary, other: &RunSummary) -> Finding {
    Finding {
        claim: format!("CLD collects more data in total than {}", other.scheme),
        holds: cld.total_bits > other.total_bits,
        measured: format!(
            "CLD {:.2} Mbit in {:.1} s ({:.3} Mbit/s); {} {:.2} Mbit in {:.1} s ({:.3} Mbit/s); \
             difference {:+.1} %",
            mbit(cld.total_bits),
            cld.time_s,
            mbit(cld.total_bits) / cld.time_s,
            other.scheme,
            mbit(other.total_bits),
            other.time_s,
            mbit(other.total_bits) / other.time_s,
            percent(cld.total_bits, other.total_bits)
        ),
    }
}

/// CLD's mean classification error over the models, then each model's, is lower than RDA's.
fn lower_errors(cld: &RunSummary, rda: &RunSummary) -> Vec<Finding> {
    let mean =
        |r: &RunSummary| r.classification_error.values().sum::<f64>() / r.classification_error.len().max(1) as f64;
    let mut out = vec![Finding {
        claim: "CLD's mean classification error over the models (what its C2 term minimises) is \
                lower than RDA's"
            .into(),
        holds: mean(cld) < mean(rda),
        measured: format!(
            "CLD {:.5}, RDA {:.5}; difference {:+.2} %",
            mean(cld),
            mean(rda),
            percent(mean(cld), mean(rda))
        ),
    }];
    for (model, e_cld) in &cld.classification_error {
        let e_rda = rda.classification_error.get(model).copied().unwrap_or(f64::NAN);
        out.push(Finding {
            claim: format!("CLD's {model} classification error is lower than RDA's"),
            holds: *e_cld < e_rda,
            measured: format!(
                "CLD {e_cld:.5} ({:.0} samples), RDA {e_rda:.5} ({:.0} samples); difference {:+.2} %",
                cld.samples.get(model).copied().unwrap_or(f64::NAN),
                rda.samples.get(model).copied().unwrap_or(f64::NAN),
                percent(*e_cld, e_rda)
            ),
        });
    }
    out
}

/// Whether the simulated world's sensor differs from the planner's.
fn truth_differs(model: &Sensor, truth: &Sensor) -> bool {
    model.default_loss != truth.default_loss
        || model.regions.len() != truth.regions.len()
        || model
            .regions
            .iter()
            .zip(&truth.regions)
            .any(|(a, b)| a.vertices != b.vertices || a.loss != b.loss || a.los != b.los)
}

/// Names of the sensors whose simulated channel differs from the planner's model.
fn truth_overrides(scenario: &Scenario) -> Vec<String> {
    scenario
        .mission
        .sensors
        .iter()
        .zip(&scenario.truth_sensors)
        .filter(|(m, t)| truth_differs(m, t))
        .map(|(m, _)| m.name.clone())
        .collect()
}

fn conditions(scenario: &Scenario) -> String {
    let m = &scenario.mission;
    let truth = truth_overrides(scenario);
    let channel = if truth.is_empty() {
        "the simulated channel is the planner's model".to_string()
    } else {
        format!("the simulated channel differs from the planner's model for {}", truth.join(", "))
    };
    let movers = scenario.movers.iter().filter(|m| m.is_some()).count();
    let motion = if movers == 0 {
        String::new()
    } else {
        format!(
            " {movers} obstacles move; the collision check is continuous between the steps \
             against the moving shapes (`sim/continuous.rs`)."
        )
    };
    format!(
        "Closed loop on scenario `{}`: the exact robot model, T0 = {} s, horizon {}, the \
         scenario's weights (tracking {}, rate {}, learning {}, safety {}), exact collision checks \
         with parry; {channel}.{motion} Data is credited along the driven path (trapezoid rule on the true \
         rate).",
        m.name,
        m.settings.step_s,
        m.settings.horizon,
        m.weights.tracking,
        m.weights.rate,
        m.weights.learning,
        m.weights.safety
    )
}

/// The runs as one Markdown table; `first` names the first column and its values.
fn table(scenario: &Scenario, first: (&str, Vec<String>), runs: &[&RunSummary]) -> String {
    let m = &scenario.mission;
    let mut head = vec![
        first.0.to_string(),
        "end".into(),
        "stalled plans (first after s)".into(),
        "time (s)".into(),
        "collisions".into(),
        "min clearance (m)".into(),
        "path (m)".into(),
        "tracking RMSE (m)".into(),
    ];
    let movers = scenario.movers.iter().any(Option::is_some);
    if movers {
        head.extend(["min clearance static / movers (m)".into(), "closest mover".into(), "waiting (s)".into()]);
    }
    head.extend(m.sensors.iter().map(|s| format!("{} (Mbit)", s.name)));
    head.push("total (Mbit)".into());
    head.extend(m.sensors.iter().map(|s| format!("{} NLoS (s)", s.name)));
    head.extend(m.models.iter().map(|e| format!("{} samples", e.name)));
    head.extend(m.models.iter().map(|e| format!("{} error", e.name)));
    head.push("solve p50/p90/p99/max (ms)".into());
    let mut s = format!("| {} |\n|{}\n", head.join(" | "), "---|".repeat(head.len()));
    for (label, r) in first.1.iter().zip(runs) {
        let mut row = vec![
            label.clone(),
            format!("{:?}", r.end_reason),
            match r.stall_report_delay_s {
                Some(delay) => format!("{} ({delay:.1})", r.stalled_plans),
                None => r.stalled_plans.to_string(),
            },
            format!("{:.1}", r.time_s),
            r.collisions.to_string(),
            format!("{:.3}", r.min_clearance_m),
            format!("{:.2}", r.path_length_m),
            format!("{:.3}", r.tracking_rmse_m),
        ];
        if movers {
            row.push(format!("{:.3} / {:.3}", r.min_clearance_static_m, r.min_clearance_moving_m));
            row.push(r.closest_mover.as_ref().map_or("-".into(), |c| format!("{} at {:.1} s", c.obstacle, c.time_s)));
            row.push(format!("{:.1}", r.waiting_time_s));
        }
        row.extend(m.sensors.iter().map(|k| format!("{:.2}", mbit(r.data_bits.get(&k.name).copied().unwrap_or(0.0)))));
        row.push(format!("{:.2}", mbit(r.total_bits)));
        row.extend(m.sensors.iter().map(|k| format!("{:.1}", r.nlos_time_s.get(&k.name).copied().unwrap_or(0.0))));
        row.extend(m.models.iter().map(|e| format!("{:.0}", r.samples.get(&e.name).copied().unwrap_or(0.0))));
        row.extend(
            m.models.iter().map(|e| format!("{:.5}", r.classification_error.get(&e.name).copied().unwrap_or(f64::NAN))),
        );
        let p = r.solve_ms;
        row.push(format!("{:.1}/{:.1}/{:.1}/{:.1}", p.p50, p.p90, p.p99, p.max));
        let _ = writeln!(s, "| {} |", row.join(" | "));
    }
    s
}

fn write(path: &Path, text: &str) -> Result<(), ReportError> {
    std::fs::write(path, text).map_err(|source| ReportError::Io { path: path.display().to_string(), source })
}

fn json<T: Serialize>(value: &T) -> String {
    serde_json::to_string_pretty(value).expect("report types serialize (non-finite numbers become null)")
}

fn create_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io { path: dir.display().to_string(), source })
}

/// The comparison's Markdown: conditions, the table, and what the numbers say about the
/// paper's statements.
pub fn comparison_markdown(scenario: &Scenario, runs: &[SchemeRun]) -> String {
    let summaries: Vec<&RunSummary> = runs.iter().map(|r| &r.summary).collect();
    let labels = summaries.iter().map(|r| r.scheme.clone()).collect();
    let mut md = format!("# Closed-loop comparison on `{}`\n\n", scenario.mission.name);
    md += &table(scenario, ("scheme", labels), &summaries);
    md += "\nData in Mbit (10^6 bits); error = Psi_e(A_e + collected samples); solve = wall time of one replan.\n";
    md += "\n## What we measured\n\n";
    md += &conditions(scenario);
    if scenario.movers.iter().any(Option::is_some) {
        md += if summaries.iter().any(|r| r.lidar.is_some()) {
            " The planner was told how the movers move only as perception estimated it from the \
             lidar (below)."
        } else if summaries.iter().all(|r| r.prediction) {
            " The planner was told each mover's current velocity (and growth)."
        } else {
            " `--no-prediction`: the planner was told nothing about how the obstacles move (each \
             static at its current pose)."
        };
    }
    md += "\n\n";
    let owned: Vec<RunSummary> = summaries.iter().map(|r| (*r).clone()).collect();
    let found = findings(&owned);
    if found.is_empty() {
        md += "These schemes alone allow no comparison with the paper's statements.\n";
    }
    for f in &found {
        let _ = writeln!(
            md,
            "- **{}**: {}. Measured: {}.",
            if f.holds { "holds" } else { "does not hold" },
            f.claim,
            f.measured
        );
    }
    md += &time_note(&owned);
    md += &learning_markdown(&scenario.mission.models, &summaries);
    md += &super::lidar_report::lidar_markdown(scenario, &summaries);
    md
}

/// Data is rate integrated over time: how much of the spread in data the spread in mission
/// time explains, at the mean data rate of the runs that reached the goal.
fn time_note(runs: &[RunSummary]) -> String {
    let timed: Vec<&RunSummary> = runs.iter().filter(|r| r.reached_goal && r.time_s > 0.0).collect();
    let (Some(short), Some(long)) = (
        timed.iter().min_by(|a, b| a.time_s.total_cmp(&b.time_s)),
        timed.iter().max_by(|a, b| a.time_s.total_cmp(&b.time_s)),
    ) else {
        return String::new();
    };
    if timed.len() < 2 {
        return String::new();
    }
    let rate = timed.iter().map(|r| mbit(r.total_bits) / r.time_s).sum::<f64>() / timed.len() as f64;
    format!(
        "\nData is rate integrated over time: among the runs that reached the goal, mission times \
         range from {:.1} s ({}) to {:.1} s ({}); at their mean data rate of {:.3} Mbit/s that \
         difference alone is worth {:.2} Mbit.\n",
        short.time_s,
        short.scheme,
        long.time_s,
        long.scheme,
        rate,
        rate * (long.time_s - short.time_s)
    )
}

#[derive(Serialize)]
struct ComparisonFile<'a> {
    scenario: &'a str,
    truth_overrides: Vec<String>,
    schemes: BTreeMap<&'a str, &'a RunSummary>,
    findings: Vec<Finding>,
}

/// Writes the comparison of `runs` on `scenario` into `dir` (created if needed) and returns
/// the files written.
pub fn write_comparison(dir: &Path, scenario: &Scenario, runs: &[SchemeRun]) -> Result<Vec<PathBuf>, ReportError> {
    create_dir(dir)?;
    let summaries: Vec<RunSummary> = runs.iter().map(|r| r.summary.clone()).collect();
    let file = ComparisonFile {
        scenario: &scenario.mission.name,
        truth_overrides: truth_overrides(scenario),
        schemes: runs.iter().map(|r| (r.summary.scheme.as_str(), &r.summary)).collect(),
        findings: findings(&summaries),
    };
    let paths: Vec<PathBuf> =
        ["summary.json", "summary.md", "trajectories.svg", "trajectories.png", "data.png", "errors.png"]
            .iter()
            .map(|f| dir.join(f))
            .collect();
    write(&paths[0], &json(&file))?;
    write(&paths[1], &comparison_markdown(scenario, runs))?;
    let scene = Scene::of(scenario);
    let panels: Vec<Panel> = runs
        .iter()
        .map(|r| Panel { title: panel_title(&r.summary.scheme, &r.summary), trajectory: r.trajectory.clone() })
        .collect();
    figures::trajectories(&paths[2], &paths[3], &scene, &panels)?;
    let groups: Vec<String> = summaries.iter().map(|r| r.scheme.clone()).collect();
    let m = &scenario.mission;
    let data = Bars {
        title: format!("Data collected per sensor ({})", m.name),
        y_desc: "data (Mbit)".into(),
        groups: groups.clone(),
        series: m
            .sensors
            .iter()
            .map(|k| (k.name.clone(), summaries.iter().map(|r| mbit(r.data_bits[&k.name])).collect()))
            .collect(),
        decimals: 1,
    };
    figures::bar_chart(&paths[4], &data)?;
    let errors = Bars {
        title: format!("Classification error after the mission ({})", m.name),
        y_desc: "error Psi(A + collected)".into(),
        groups,
        series: m
            .models
            .iter()
            .map(|e| (e.name.clone(), summaries.iter().map(|r| r.classification_error[&e.name]).collect()))
            .collect(),
        decimals: 4,
    };
    figures::bar_chart(&paths[5], &errors)?;
    Ok(paths)
}

fn panel_title(label: &str, r: &RunSummary) -> String {
    format!(
        "{label}: {:?} at {:.1} s, {:.1} Mbit, RMSE {:.2} m",
        r.end_reason,
        r.time_s,
        mbit(r.total_bits),
        r.tracking_rmse_m
    )
}

/// One run of a sweep: the weight's value and the run.
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// The weight's value.
    pub value: f64,
    /// The run.
    pub run: SchemeRun,
}

#[derive(Serialize)]
struct SweepFile<'a> {
    scenario: &'a str,
    scheme: &'a str,
    weight: &'a str,
    field: &'a str,
    points: Vec<SweepPointFile<'a>>,
}

#[derive(Serialize)]
struct SweepPointFile<'a> {
    value: f64,
    summary: &'a RunSummary,
}

/// The sweep's Markdown: conditions and one table row per value.
pub fn sweep_markdown(scenario: &Scenario, spec: &SweepSpec, scheme: Scheme, runs: &[SweepRun]) -> String {
    let mut md =
        format!("# Sweep of {} ({}) for {} on `{}`\n\n", spec.name, spec.field, scheme.name(), scenario.mission.name);
    let labels = runs.iter().map(|r| format!("{} = {}", spec.name, r.value)).collect();
    let summaries: Vec<&RunSummary> = runs.iter().map(|r| &r.run.summary).collect();
    md += &table(scenario, (spec.name.as_str(), labels), &summaries);
    md += "\n";
    md += &conditions(scenario);
    md += " Only the swept weight changes between rows.\n";
    md
}

/// Writes a sweep of `spec` for `scheme` on `scenario` into `dir` and returns the files written.
pub fn write_sweep(
    dir: &Path,
    scenario: &Scenario,
    spec: &SweepSpec,
    scheme: Scheme,
    runs: &[SweepRun],
) -> Result<Vec<PathBuf>, ReportError> {
    create_dir(dir)?;
    let paths: Vec<PathBuf> =
        ["sweep.json", "sweep.md", "sweep.png", "sweep-trajectories.svg", "sweep-trajectories.png"]
            .iter()
            .map(|f| dir.join(f))
            .collect();
    let file = SweepFile {
        scenario: &scenario.mission.name,
        scheme: scheme.name(),
        weight: &spec.name,
        field: spec.field,
        points: runs.iter().map(|r| SweepPointFile { value: r.value, summary: &r.run.summary }).collect(),
    };
    write(&paths[0], &json(&file))?;
    write(&paths[1], &sweep_markdown(scenario, spec, scheme, runs))?;
    let m = &scenario.mission;
    let xs: Vec<f64> = runs.iter().map(|r| r.value).collect();
    let mut data: Vec<(String, Vec<f64>)> = m
        .sensors
        .iter()
        .map(|k| (k.name.clone(), runs.iter().map(|r| mbit(r.run.summary.data_bits[&k.name])).collect()))
        .collect();
    data.push(("total".into(), runs.iter().map(|r| mbit(r.run.summary.total_bits)).collect()));
    let charts = [
        Lines { title: format!("Data collected ({})", scheme.name()), y_desc: "data (Mbit)".into(), series: data },
        Lines {
            title: format!("Tracking error ({})", scheme.name()),
            y_desc: "tracking RMSE (m)".into(),
            series: vec![(
                "RMSE to the reference".into(),
                runs.iter().map(|r| r.run.summary.tracking_rmse_m).collect(),
            )],
        },
    ];
    figures::sweep_chart(&paths[2], &format!("{} ({})", spec.name, spec.field), &xs, &charts)?;
    let panels: Vec<Panel> = runs
        .iter()
        .map(|r| Panel {
            title: panel_title(&format!("{} = {}", spec.name, r.value), &r.run.summary),
            trajectory: r.run.trajectory.clone(),
        })
        .collect();
    figures::trajectories(&paths[3], &paths[4], &Scene::of(scenario), &panels)?;
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::closed_loop::EndReason;
    use crate::stats::Percentiles;

    fn summary(scheme: Scheme, goal: bool, bits: f64, cnn_error: f64, rmse: f64) -> RunSummary {
        RunSummary {
            scheme: scheme.name().into(),
            reached_goal: goal,
            end_reason: if goal { EndReason::Goal } else { EndReason::Deadlock },
            steps: 100,
            time_s: 20.0,
            collisions: 0,
            min_clearance_m: 0.2,
            collision_events: Vec::new(),
            min_clearance_static_m: 0.2,
            min_clearance_moving_m: f64::INFINITY,
            closest_mover: None,
            waiting_time_s: 0.0,
            prediction: true,
            path_length_m: 18.0,
            tracking_rmse_m: rmse,
            data_bits: [("s1".to_string(), bits)].into(),
            total_bits: bits,
            nlos_time_s: BTreeMap::new(),
            samples: [("cnn".to_string(), bits / 2e4)].into(),
            classification_error: [("cnn".to_string(), cnn_error)].into(),
            solve_ms: Percentiles::of(&[1.0]),
            statuses: BTreeMap::new(),
            stalled_plans: 0,
            stall_report_delay_s: None,
            lidar: None,
        }
    }

    #[test]
    fn findings_follow_the_numbers() {
        let runs = vec![
            summary(Scheme::PmmCommu, false, 5e7, 0.2, 0.9),
            summary(Scheme::Obca, true, 8e7, 0.1, 0.5),
            summary(Scheme::Rda, true, 7e7, 0.12, 0.5),
            summary(Scheme::RdaCommu, true, 7e7, 0.11, 0.6),
            summary(Scheme::Cld, true, 7.5e7, 0.1, 0.7),
        ];
        let f = findings(&runs);
        let holds = |needle: &str| f.iter().find(|x| x.claim.contains(needle)).map(|x| x.holds);
        assert_eq!(holds("never collide"), Some(true));
        assert_eq!(holds("CLD reaches"), Some(true));
        assert_eq!(holds("PMM+Commu"), Some(true));
        assert_eq!(holds("than rda"), Some(true));
        assert_eq!(holds("than obca"), Some(false));
        assert_eq!(holds("cnn classification"), Some(true));
        assert_eq!(holds("mean classification"), Some(true));
        assert_eq!(holds("bends"), Some(true));
        assert!(findings(&runs[..1]).is_empty(), "PMM+Commu alone allows no comparison");
    }
}
