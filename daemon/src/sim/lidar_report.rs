//! The `lidar` section of a comparison's `summary.md` (runs with `--perception lidar`): the
//! lidar the planner saw through, the scans refused, and per scheme and mover how well
//! perception estimated its velocity (`sim/estimate_error.rs` says how each figure is made).

use std::fmt::Write as _;

use super::estimate_error::{ASSOCIATION_M, USABLE_MPS};
use super::summary::RunSummary;
use crate::scenario::Scenario;

/// The section, empty when no run is a lidar run.
pub(crate) fn lidar_markdown(scenario: &Scenario, runs: &[&RunSummary]) -> String {
    let lidar: Vec<(&str, &super::lidar::LidarReport)> =
        runs.iter().filter_map(|r| r.lidar.as_ref().map(|l| (r.scheme.as_str(), l))).collect();
    if lidar.is_empty() {
        return String::new();
    }
    let l = &scenario.lidar;
    let mut md = format!(
        "\n## Obstacles from the lidar\n\nThe planner got no true mover and no true velocity: only \
         what the perception crate made of a simulated lidar's scans ({} beams over {:.0} degrees, \
         {} m, {} m of range noise, {} Hz), stamped with the newest scan's time. A mover counts as \
         seen in a scan when a piece lies within {ASSOCIATION_M} m of its true shape; an estimate is \
         usable within {USABLE_MPS} m/s of its true velocity; \"to usable\" runs from its first \
         sighting while moving.\n\n",
        l.beams,
        l.field_of_view.to_degrees(),
        l.max_range,
        l.range_noise,
        l.rate_hz
    );
    md += &phantoms(&lidar);
    md += "| scheme | scans (refused) | mover | script | seen in | velocity RMSE (m/s) | median error (m/s) | largest error (m/s) | to usable (s) |\n";
    md += "|---|---|---|---|---|---|---|---|---|\n";
    let opt = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |v| format!("{v:.d$}"));
    for (scheme, report) in lidar {
        for m in &report.movers {
            let _ = writeln!(
                md,
                "| {scheme} | {} ({}) | {} | {} | {} | {} | {} | {} | {} |",
                report.scans,
                report.refused_scans,
                m.name,
                m.script,
                m.scans_seen,
                opt(m.rmse_mps, 3),
                opt(m.median_error_mps, 3),
                opt(m.max_error_mps, 3),
                opt(m.to_usable_s, 1)
            );
        }
    }
    md
}

/// A line on the pieces published as moving that lie on no mover, per scheme.
fn phantoms(lidar: &[(&str, &super::lidar::LidarReport)]) -> String {
    let each: Vec<String> = lidar
        .iter()
        .map(|(scheme, r)| format!("{scheme} {} in {} of {} scans", r.phantoms.pieces, r.phantoms.scans, r.scans))
        .collect();
    format!(
        "Pieces published as moving farther than {ASSOCIATION_M} m from every mover (static clutter taken for a \
         mover): {}.\n\n",
        each.join("; ")
    )
}
