//! The movers in a trajectory panel: each mover's path (the track of its vertex centroid over
//! the run, dashed) and its footprint at a few instants, beside the robot's footprint at the
//! same instants in the same colour, so that where each was at one moment reads at a glance;
//! and, outlined in black, each mover where it was when the run ended.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::model::geometry::{ConvexPolygon2, Pose2, Vec2};
use crate::model::kinematics::State;
use crate::scenario::mover::Mover;
use crate::scenario::Scenario;

/// Seconds between two instants drawn.
pub(crate) const INSTANT_EVERY_S: f64 = 3.0;

/// The colour of the k-th instant (cycling; 0 s is the first).
const INSTANT: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

const TRACK: RGBColor = RGBColor(90, 90, 90);

/// The colour of instant `k`.
pub(crate) fn instant_colour(k: usize) -> RGBColor {
    INSTANT[k % INSTANT.len()]
}

/// One mover of the scene: its time-0 shape and its script.
#[derive(Debug, Clone)]
pub(crate) struct MoverFigure {
    initial: ConvexPolygon2,
    mover: Mover,
}

/// The scenario's movers.
pub(crate) fn movers_of(scenario: &Scenario) -> Vec<MoverFigure> {
    scenario
        .obstacles
        .iter()
        .zip(&scenario.movers)
        .filter_map(|(o, m)| m.as_ref().map(|m| MoverFigure { initial: o.clone(), mover: m.clone() }))
        .collect()
}

impl MoverFigure {
    /// Vertices at time `t`.
    fn at(&self, t: f64) -> Vec<(f64, f64)> {
        self.mover.shape_at(&self.initial, t).vertices().iter().map(|v| (v.x, v.y)).collect()
    }

    /// Every vertex the mover takes over `[0, end_s]` sampled every 0.1 s (for the bounds).
    pub(crate) fn extent(&self, end_s: f64) -> Vec<(f64, f64)> {
        samples(end_s, 0.1).flat_map(|t| self.at(t)).collect()
    }
}

/// `0, every, 2 every, ...` up to `end_s`, and `end_s`.
fn samples(end_s: f64, every: f64) -> impl Iterator<Item = f64> {
    let n = (end_s.max(0.0) / every).floor() as usize;
    (0..=n).map(move |k| k as f64 * every).chain(std::iter::once(end_s.max(0.0)))
}

/// The instants drawn in a run of `end_s` seconds.
fn instants(end_s: f64) -> impl Iterator<Item = (usize, f64)> {
    let n = (end_s.max(0.0) / INSTANT_EVERY_S).floor() as usize;
    (0..=n).map(|k| (k, k as f64 * INSTANT_EVERY_S))
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the movers' tracks over `[0, end_s]` and their footprints at the instants.
pub(crate) fn draw_movers<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    movers: &[MoverFigure],
    end_s: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for m in movers {
        let track: Vec<(f64, f64)> = samples(end_s, 0.05)
            .map(|t| m.mover.shape_at(&m.initial, t).centroid())
            .map(|c: Vec2| (c.x, c.y))
            .collect();
        chart.draw_series(DashedLineSeries::new(track, 6, 4, TRACK.stroke_width(1)))?;
        for (k, t) in instants(end_s) {
            let pts = m.at(t);
            let colour = instant_colour(k);
            chart.draw_series(std::iter::once(Polygon::new(pts.clone(), colour.mix(0.25).filled())))?;
            let mut ring = pts;
            ring.push(ring[0]);
            chart.draw_series(std::iter::once(PathElement::new(ring, colour.stroke_width(2))))?;
        }
        // Where it was when the run ended (beside the robot's last footprint): black.
        let mut ring = m.at(end_s);
        ring.push(ring[0]);
        chart.draw_series(std::iter::once(PathElement::new(ring, BLACK.stroke_width(2))))?;
    }
    Ok(())
}

/// Outlines the robot's footprint at the instants, in their colours (`trajectory[i]` is the
/// state at `i step_s`).
pub(crate) fn draw_robot_instants<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    footprint: &[(f64, f64)],
    trajectory: &[State],
    step_s: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let end_s = trajectory.len().saturating_sub(1) as f64 * step_s;
    for (k, t) in instants(end_s) {
        let Some(s) = trajectory.get((t / step_s).round() as usize) else { continue };
        let pose = Pose2::new(s[0], s[1], s[2]);
        let mut ring: Vec<(f64, f64)> = footprint
            .iter()
            .map(|&(x, y)| {
                let w = pose.apply(Vec2::new(x, y));
                (w.x, w.y)
            })
            .collect();
        ring.push(ring[0]);
        chart.draw_series(std::iter::once(PathElement::new(ring, instant_colour(k).stroke_width(3))))?;
    }
    Ok(())
}
