//! The comparison's figures, drawn with plotters: the trajectories of several runs on one map
//! (one panel per run, one scale for all panels), grouped bar charts, and a weight sweep.
//!
//! Text is rendered with plotters' `ab_glyph` backend and the DejaVu Sans font embedded in the
//! binary (`assets/DejaVuSans.ttf`, Bitstream Vera licence beside it): PNG output then needs no
//! system font library, so figures come out the same on any machine. SVG output carries its
//! text as `<text>` elements in `sans-serif`.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use thiserror::Error;

use super::figures_movers::{self, instant_colour, movers_of, MoverFigure, INSTANT_EVERY_S};
use crate::model::geometry::{clip_to_box, Crossing, Pose2, Vec2};
use crate::model::kinematics::State;
use crate::scenario::Scenario;

const FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const FONT: &str = "sans-serif";

/// Why a figure could not be drawn.
#[derive(Debug, Error)]
#[error("cannot draw {path}: {message}")]
pub struct FigureError {
    /// The file being drawn.
    pub path: String,
    /// What plotters (or the font) reported.
    pub message: String,
}

fn font_ready(path: &Path) -> Result<(), FigureError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()) {
        Ok(())
    } else {
        Err(FigureError { path: path.display().to_string(), message: "the embedded font is not a valid font".into() })
    }
}

fn fail<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> FigureError + '_ {
    move |e| FigureError { path: path.display().to_string(), message: e.to_string() }
}

/// A point in the plane, metres.
type Point = (f64, f64);

/// The fixed part of the map: what every trajectory panel shows.
#[derive(Debug, Clone)]
pub struct Scene {
    obstacles: Vec<Vec<Point>>,
    /// Whether each obstacle moves (movers are drawn by `figures_movers`, not in black).
    moving: Vec<bool>,
    sensors: Vec<(String, Point)>,
    reference: Vec<Point>,
    nlos: Vec<(String, Vec<Point>)>,
    footprint: Vec<Point>,
    goal: Point,
    goal_tolerance: f64,
    footprint_every: usize,
    step_s: f64,
    movers: Vec<MoverFigure>,
}

impl Scene {
    /// The scene of `scenario`: obstacles, sensors, reference, goal, and the NLoS regions of the
    /// simulated world (its `truth_sensors`); footprints are drawn once per second of driving.
    pub fn of(scenario: &Scenario) -> Self {
        let m = &scenario.mission;
        let pt = |v: &Vec2| (v.x, v.y);
        Self {
            obstacles: scenario.obstacles.iter().map(|o| o.vertices().iter().map(pt).collect()).collect(),
            moving: (0..scenario.obstacles.len())
                .map(|i| scenario.movers.get(i).is_some_and(Option::is_some))
                .collect(),
            sensors: scenario.truth_sensors.iter().map(|s| (s.name.clone(), pt(&s.position))).collect(),
            reference: m.reference.iter().map(pt).collect(),
            nlos: scenario
                .truth_sensors
                .iter()
                .flat_map(|s| {
                    s.regions
                        .iter()
                        .filter(|r| !r.los)
                        .map(move |r| (format!("{} NLoS", s.name), r.vertices.iter().map(pt).collect()))
                })
                .collect(),
            footprint: m.robot.footprint.vertices().iter().map(pt).collect(),
            goal: pt(&m.goal()),
            goal_tolerance: m.goal_tolerance,
            footprint_every: (1.0 / m.settings.step_s).round().max(1.0) as usize,
            step_s: m.settings.step_s,
            movers: movers_of(scenario),
        }
    }

    /// Seconds a trajectory of `states` covers.
    fn duration(&self, states: &[State]) -> f64 {
        states.len().saturating_sub(1) as f64 * self.step_s
    }

    /// The legend's height: a second row for the movers' instants when there are movers.
    fn legend_h(&self) -> u32 {
        if self.movers.is_empty() {
            LEGEND_H
        } else {
            2 * LEGEND_H
        }
    }

    /// Bounds `(x0, x1, y0, y1)` of the obstacles, sensors, reference and `extra` points,
    /// padded by half a metre.
    fn bounds(&self, extra: impl Iterator<Item = Point>) -> (f64, f64, f64, f64) {
        let pts = self
            .obstacles
            .iter()
            .flatten()
            .copied()
            .chain(self.sensors.iter().map(|s| s.1))
            .chain(self.reference.iter().copied())
            .chain(extra);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        (x0 - 0.5, x1 + 0.5, y0 - 0.5, y1 + 0.5)
    }
}

/// One trajectory panel: its title and the driven states.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// The start and the state after every step.
    pub trajectory: Vec<State>,
}

/// Clips a simple polygon to the box `(x0, x1, y0, y1)` ([`clip_to_box`], inclusive crossings).
fn clip(poly: &[Point], bounds: (f64, f64, f64, f64)) -> Vec<Point> {
    let vertices: Vec<Vec2> = poly.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
    clip_to_box(&vertices, bounds, Crossing::Inclusive).iter().map(|v| (v.x, v.y)).collect()
}

const OBSTACLE: RGBColor = BLACK;
const SENSOR: RGBColor = RGBColor(220, 20, 20);
const REFERENCE: RGBColor = RGBColor(0, 150, 0);
const FOOTPRINT: RGBColor = RGBColor(250, 200, 0);
const FOOTPRINT_EDGE: RGBColor = RGBColor(160, 120, 0);
const DRIVEN: RGBColor = RGBColor(20, 60, 230);
const NLOS: RGBColor = RGBColor(120, 120, 170);
/// Colours of the series of the bar and sweep charts.
const SERIES: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

const PANEL_W: u32 = 760;
const LEGEND_H: u32 = 46;

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scene: &Scene,
    longest_s: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = (FONT, 16).into_font();
    let items: [(&str, ShapeStyle, u8); 6] = [
        ("obstacle", OBSTACLE.filled(), 0),
        ("sensor", SENSOR.filled(), 1),
        ("reference", REFERENCE.stroke_width(3), 2),
        ("footprint (every 1 s)", FOOTPRINT.filled(), 0),
        ("driven path", DRIVEN.stroke_width(3), 2),
        ("NLoS region", NLOS.mix(0.35).filled(), 0),
    ];
    let mut x = 12;
    let y = (LEGEND_H / 2) as i32;
    for (label, style, kind) in items {
        match kind {
            0 => area.draw(&Rectangle::new([(x, y - 8), (x + 22, y + 8)], style))?,
            1 => area.draw(&Circle::new((x + 11, y), 6, style))?,
            _ => area.draw(&PathElement::new(vec![(x, y), (x + 22, y)], style))?,
        }
        area.draw(&Text::new(label, (x + 28, y - 9), font.clone()))?;
        let (w, _) = area.estimate_text_size(label, &TextStyle::from(font.clone()))?;
        x += 28 + w as i32 + 22;
    }
    if scene.movers.is_empty() {
        return Ok(());
    }
    // Second row: the movers' tracks and the colour of each instant (robot and movers alike).
    let y = y + LEGEND_H as i32;
    let mut x = 12;
    area.draw(&PathElement::new(vec![(x, y), (x + 22, y)], RGBColor(90, 90, 90).stroke_width(2)))?;
    let label = "mover track (black outline: at the end); robot (outline) and movers at";
    area.draw(&Text::new(label, (x + 28, y - 9), font.clone()))?;
    x += 28 + area.estimate_text_size(label, &TextStyle::from(font.clone()))?.0 as i32 + 16;
    let n = (longest_s.max(0.0) / INSTANT_EVERY_S).floor() as usize;
    for k in 0..=n.min(11) {
        let label = format!("{:.0} s", k as f64 * INSTANT_EVERY_S);
        area.draw(&Rectangle::new([(x, y - 8), (x + 16, y + 8)], instant_colour(k).filled()))?;
        area.draw(&Text::new(label.clone(), (x + 20, y - 9), font.clone()))?;
        x += 20 + area.estimate_text_size(&label, &TextStyle::from(font.clone()))?.0 as i32 + 12;
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scene: &Scene,
    panel: &Panel,
    bounds: (f64, f64, f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (x0, x1, y0, y1) = bounds;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 18))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .max_light_lines(0)
        .bold_line_style(RGBColor(230, 230, 230))
        .draw()?;
    let mut nlos_labels = Vec::new();
    for (name, region) in &scene.nlos {
        let poly = clip(region, bounds);
        if poly.len() >= 3 {
            let n = poly.len() as f64;
            let c = (poly.iter().map(|p| p.0).sum::<f64>() / n, poly.iter().map(|p| p.1).sum::<f64>() / n);
            chart.draw_series(std::iter::once(Polygon::new(poly, NLOS.mix(0.3).filled())))?;
            nlos_labels.push(Text::new(name.clone(), c, (FONT, 13).into_font().color(&NLOS.mix(0.9))));
        }
    }
    for (o, moves) in scene.obstacles.iter().zip(&scene.moving) {
        if !moves {
            chart.draw_series(std::iter::once(Polygon::new(o.clone(), OBSTACLE.filled())))?;
        }
    }
    figures_movers::draw_movers(&mut chart, &scene.movers, scene.duration(&panel.trajectory))?;
    chart.draw_series(LineSeries::new(scene.reference.iter().copied(), REFERENCE.stroke_width(2)))?;
    let goal_ring = (0..=36).map(|i| {
        let a = i as f64 * std::f64::consts::TAU / 36.0;
        (scene.goal.0 + scene.goal_tolerance * a.cos(), scene.goal.1 + scene.goal_tolerance * a.sin())
    });
    chart.draw_series(LineSeries::new(goal_ring, REFERENCE.stroke_width(2)))?;
    let every = scene.footprint_every;
    let last = panel.trajectory.len().saturating_sub(1);
    for (i, s) in panel.trajectory.iter().enumerate() {
        if i % every != 0 && i != last {
            continue;
        }
        let pose = Pose2::new(s[0], s[1], s[2]);
        let pts: Vec<Point> = scene
            .footprint
            .iter()
            .map(|&(x, y)| {
                let w = pose.apply(Vec2::new(x, y));
                (w.x, w.y)
            })
            .collect();
        chart.draw_series(std::iter::once(Polygon::new(pts.clone(), FOOTPRINT.mix(0.7).filled())))?;
        let mut ring = pts;
        ring.push(ring[0]);
        chart.draw_series(std::iter::once(PathElement::new(ring, FOOTPRINT_EDGE.stroke_width(1))))?;
    }
    if !scene.movers.is_empty() {
        figures_movers::draw_robot_instants(&mut chart, &scene.footprint, &panel.trajectory, scene.step_s)?;
    }
    chart.draw_series(LineSeries::new(panel.trajectory.iter().map(|s| (s[0], s[1])), DRIVEN.stroke_width(2)))?;
    for (name, p) in &scene.sensors {
        chart.draw_series(std::iter::once(Circle::new(*p, 6, SENSOR.filled())))?;
        chart.draw_series(std::iter::once(Text::new(
            name.clone(),
            (p.0 + 0.2, p.1 + 0.15),
            (FONT, 15).into_font().color(&SENSOR),
        )))?;
    }
    chart.draw_series(nlos_labels)?;
    Ok(())
}

fn draw_trajectories<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    scene: &Scene,
    panels: &[Panel],
    bounds: (f64, f64, f64, f64),
    grid: (usize, usize),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (legend, body) = root.split_vertically(scene.legend_h());
    let longest = panels.iter().map(|p| scene.duration(&p.trajectory)).fold(0.0, f64::max);
    draw_legend(&legend, scene, longest)?;
    let cells = body.split_evenly(grid);
    for (cell, panel) in cells.iter().zip(panels) {
        draw_panel(cell, scene, panel, bounds)?;
    }
    root.present()
}

/// Draws one panel per run into `svg` and `png`, all panels on the same metric scale (the
/// bounds of the map and of every trajectory), two panels per row, under one legend.
pub fn trajectories(svg: &Path, png: &Path, scene: &Scene, panels: &[Panel]) -> Result<(), FigureError> {
    font_ready(png)?;
    let longest = panels.iter().map(|p| scene.duration(&p.trajectory)).fold(0.0, f64::max);
    let movers = scene.movers.iter().flat_map(|m| m.extent(longest));
    let bounds = scene.bounds(panels.iter().flat_map(|p| p.trajectory.iter().map(|s| (s[0], s[1]))).chain(movers));
    let (x0, x1, y0, y1) = bounds;
    let cols = if panels.len() > 1 { 2 } else { 1 };
    let rows = panels.len().div_ceil(cols).max(1);
    let plot_w = f64::from(PANEL_W - 48 - 16);
    let panel_h = (plot_w * (y1 - y0) / (x1 - x0)) as u32 + 36 + 16 + 30;
    let size = (PANEL_W * cols as u32, scene.legend_h() + panel_h * rows as u32);
    draw_trajectories(SVGBackend::new(svg, size).into_drawing_area(), scene, panels, bounds, (rows, cols))
        .map_err(fail(svg))?;
    draw_trajectories(BitMapBackend::new(png, size).into_drawing_area(), scene, panels, bounds, (rows, cols))
        .map_err(fail(png))
}

/// A grouped bar chart: one group per entry of `groups`, one bar per series in each group.
#[derive(Debug, Clone)]
pub struct Bars {
    /// Title.
    pub title: String,
    /// Label of the value axis, with its unit.
    pub y_desc: String,
    /// Group labels (the schemes).
    pub groups: Vec<String>,
    /// Series: a name (a sensor, a model) and one value per group.
    pub series: Vec<(String, Vec<f64>)>,
    /// Decimals of the values printed over the bars.
    pub decimals: usize,
}

fn draw_bars<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    bars: &Bars,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    // Each group takes one slot per series plus one empty slot; the integer x axis puts a tick
    // at every slot, labelled with the group's name at the middle of its bars.
    let n = bars.groups.len().max(1) as i32;
    let per = bars.series.len().max(1) as i32 + 1;
    let top = bars.series.iter().flat_map(|s| s.1.iter().copied()).filter(|v| v.is_finite()).fold(0.0, f64::max);
    let top = if top > 0.0 { top * 1.15 } else { 1.0 };
    let mut chart = ChartBuilder::on(&root)
        .caption(&bars.title, (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(-1..n * per, 0.0..top)?;
    let groups = bars.groups.clone();
    let label = move |x: &i32| {
        let (g, slot) = (x.div_euclid(per), x.rem_euclid(per));
        if slot == (per - 1) / 2 {
            groups.get(g as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels((n * per + 2) as usize)
        .x_label_formatter(&label)
        .y_desc(bars.y_desc.as_str())
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .light_line_style(WHITE)
        .draw()?;
    for (j, (name, values)) in bars.series.iter().enumerate() {
        let color = SERIES[j % SERIES.len()];
        let left = |i: usize| i as i32 * per + j as i32;
        chart
            .draw_series(
                values
                    .iter()
                    .enumerate()
                    .map(|(i, v)| Rectangle::new([(left(i), 0.0), (left(i) + 1, *v)], color.filled())),
            )?
            .label(name.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], color.filled()));
        chart.draw_series(values.iter().enumerate().map(|(i, v)| {
            Text::new(format!("{v:.prec$}", prec = bars.decimals), (left(i), *v + top * 0.01), (FONT, 12).into_font())
        }))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    root.present()
}

/// Draws `bars` into the PNG file `png`.
pub fn bar_chart(png: &Path, bars: &Bars) -> Result<(), FigureError> {
    font_ready(png)?;
    let width = (160 * bars.groups.len() as u32).max(700);
    draw_bars(BitMapBackend::new(png, (width, 480)).into_drawing_area(), bars).map_err(fail(png))
}

/// A line chart of several series over a weight's values.
#[derive(Debug, Clone)]
pub struct Lines {
    /// Title.
    pub title: String,
    /// Label of the value axis, with its unit.
    pub y_desc: String,
    /// Series: a name and one value per x.
    pub series: Vec<(String, Vec<f64>)>,
}

fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x_desc: &str,
    xs: &[f64],
    lines: &Lines,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (lo, hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
    let vals = lines.series.iter().flat_map(|s| s.1.iter().copied()).filter(|v| v.is_finite());
    let top = vals.fold(0.0, f64::max);
    let top = if top > 0.0 { top * 1.15 } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(&lines.title, (FONT, 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((lo - pad)..(hi + pad), 0.0..top)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(lines.y_desc.as_str())
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .max_light_lines(0)
        .draw()?;
    for (j, (name, values)) in lines.series.iter().enumerate() {
        let color = SERIES[j % SERIES.len()];
        let mut pts: Vec<(f64, f64)> = xs.iter().copied().zip(values.iter().copied()).collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(3)));
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, color.filled())))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// Draws side-by-side line charts over the swept weight's values `xs` into the PNG file `png`.
pub fn sweep_chart(png: &Path, x_desc: &str, xs: &[f64], charts: &[Lines]) -> Result<(), FigureError> {
    font_ready(png)?;
    let root = BitMapBackend::new(png, (600 * charts.len().max(1) as u32, 460)).into_drawing_area();
    let draw = || -> Result<(), DrawingAreaErrorKind<_>> {
        root.fill(&WHITE)?;
        for (cell, lines) in root.split_evenly((1, charts.len().max(1))).iter().zip(charts) {
            draw_lines(cell, x_desc, xs, lines)?;
        }
        root.present()
    };
    draw().map_err(fail(png))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_inside() {
        let square = [(-1.0, -1.0), (3.0, -1.0), (3.0, 3.0), (-1.0, 3.0)];
        let c = clip(&square, (0.0, 2.0, 0.0, 2.0));
        assert_eq!(c.len(), 4);
        for p in &c {
            assert!((0.0..=2.0).contains(&p.0) && (0.0..=2.0).contains(&p.1), "{p:?}");
        }
        let outside = [(5.0, 5.0), (6.0, 5.0), (6.0, 6.0)];
        assert!(clip(&outside, (0.0, 2.0, 0.0, 2.0)).is_empty());
    }

    /// The rectangle clip the figures had before it became four half-plane clips.
    fn box_clip_reference(poly: &[Point], (x0, x1, y0, y1): (f64, f64, f64, f64)) -> Vec<Point> {
        type Edge = (fn(Point, f64) -> f64, f64);
        let edges: [Edge; 4] = [(|p, c| p.0 - c, x0), (|p, c| c - p.0, x1), (|p, c| p.1 - c, y0), (|p, c| c - p.1, y1)];
        let mut out = poly.to_vec();
        for (inside, c) in edges {
            let input = std::mem::take(&mut out);
            for (i, &p) in input.iter().enumerate() {
                let q = input[(i + 1) % input.len()];
                let (dp, dq) = (inside(p, c), inside(q, c));
                if dp >= 0.0 {
                    out.push(p);
                }
                if (dp >= 0.0) != (dq >= 0.0) {
                    let t = dp / (dp - dq);
                    out.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
                }
            }
        }
        out
    }

    #[test]
    fn clipping_is_the_rectangle_clip_it_replaced() {
        let bounds = (-0.5, 7.25, 0.7, 9.1);
        // Coordinates on a coarse grid (many vertices exactly on a bound) and off it.
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let grid = [-3.0, -0.5, 0.0, 0.7, 2.0, 7.25, 9.1, 12.0];
        for case in 0..2000 {
            let n = 3 + (next() % 6) as usize;
            let poly: Vec<Point> = (0..n)
                .map(|_| {
                    let mut c = || {
                        let r = next();
                        if case % 2 == 0 {
                            grid[(r % grid.len() as u64) as usize]
                        } else {
                            (r % 1_000_000) as f64 * 1.6e-5 - 2.0
                        }
                    };
                    (c(), c())
                })
                .collect();
            let (new, old) = (clip(&poly, bounds), box_clip_reference(&poly, bounds));
            assert_eq!(new, old, "{poly:?}");
        }
    }
}
