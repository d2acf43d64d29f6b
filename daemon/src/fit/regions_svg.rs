//! An SVG picture of each sensor's regions, written as text: one panel per sensor showing the
//! floor, the reference path, the obstacles (grey), the sensors (the panel's own in blue), and
//! its regions (NLoS red, LoS green, translucent so that overlaps read darker).

use std::fmt::Write as _;

use super::channel::SensorLayout;
use super::regions::{Agreement, Floor};
use crate::model::geometry::Vec2;
use crate::scenario::Scenario;

/// Pixels per metre.
const SCALE: f64 = 40.0;
/// Pixels above each panel for its caption.
const CAPTION: f64 = 36.0;
/// Pixels around the floor.
const PAD: f64 = 12.0;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The picture; `layouts[k]` and `agreements[k]` belong to sensor k.
pub fn regions_svg(sc: &Scenario, floor: &Floor, layouts: &[SensorLayout], agreements: &[Agreement]) -> String {
    let size = floor.size();
    let (w, panel_h) = (size.x * SCALE + 2.0 * PAD, size.y * SCALE + 2.0 * PAD + CAPTION);
    let total_h = panel_h * sc.mission.sensors.len().max(1) as f64;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{total_h:.0}" viewBox="0 0 {w:.1} {total_h:.1}" font-family="sans-serif" font-size="13">"#
    );
    for (k, sensor) in sc.mission.sensors.iter().enumerate() {
        let top = k as f64 * panel_h + CAPTION;
        let map = |z: Vec2| (PAD + (z.x - floor.min.x) * SCALE, top + PAD + (floor.max.y - z.y) * SCALE);
        let points = |vs: &[Vec2]| {
            vs.iter()
                .map(|v| {
                    let (x, y) = map(*v);
                    format!("{x:.1},{y:.1}")
                })
                .collect::<Vec<_>>()
                .join(" ")
        };
        let layout = &layouts[k];
        let a = &agreements[k];
        let source = if layout.derived { "derived from the obstacles" } else { "from the scenario" };
        let _ = writeln!(
            s,
            r#"<text x="{PAD}" y="{:.1}">sensor {}: {} regions {source}; {} of {} grid probes NLoS by ray cast, {} disagree with the regions</text>"#,
            top - 12.0,
            escape(&sensor.name),
            layout.regions.len(),
            a.nlos,
            a.probes,
            a.disagreements
        );
        let (x0, y0) = map(Vec2::new(floor.min.x, floor.max.y));
        let _ = writeln!(
            s,
            r##"<rect x="{x0:.1}" y="{y0:.1}" width="{:.1}" height="{:.1}" fill="#ffffff" stroke="#999999"/>"##,
            size.x * SCALE,
            size.y * SCALE
        );
        for r in &layout.regions {
            let color = if r.los { "#2e9e44" } else { "#d62728" };
            let _ = writeln!(
                s,
                r#"<polygon points="{}" fill="{color}" fill-opacity="0.22" stroke="{color}" stroke-width="1"><title>{}</title></polygon>"#,
                points(&r.vertices),
                escape(&r.name)
            );
        }
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#555555" stroke-dasharray="6 4"/>"##,
            points(&sc.mission.reference)
        );
        for (o, name) in sc.obstacles.iter().zip(&sc.obstacle_names) {
            let _ = writeln!(
                s,
                r##"<polygon points="{}" fill="#666666"><title>{}</title></polygon>"##,
                points(o.vertices()),
                escape(name)
            );
        }
        for (j, other) in sc.mission.sensors.iter().enumerate() {
            let (x, y) = map(other.position);
            let (r, color) = if j == k { (6.0, "#1f5fbf") } else { (4.0, "#aaaaaa") };
            let _ = writeln!(s, r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r}" fill="{color}"/>"#);
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}" fill="{color}">{}</text>"#,
                x + 8.0,
                y - 6.0,
                escape(&other.name)
            );
        }
    }
    s.push_str("</svg>\n");
    s
}
