//! Markers out, one per namespace (RViz and Foxglove draw them): the plan's path (`plan`), the
//! robot's footprint at each planned state (`footprint`), the obstacles as the daemon was sent
//! them (`obstacles`), and the movers' predicted outlines at each step of the horizon
//! (`predicted`, translated by their velocities as the daemon predicts them, growth not drawn).

use cldnav_schema::motion::MotionWire;

use crate::msg::geometry_msgs::{Point, Vector3};
use crate::msg::std_msgs::{ColorRGBA, Header};
use crate::msg::visualization_msgs::{Marker, MarkerArray};
use crate::obstacle_set::Shapes;

/// Points of the `predicted` layer drawn at most (64 movers over a 64-step horizon would be 3 MB
/// per plan): the nearest movers' first.
const MAX_PREDICTED_POINTS: usize = 8192;

/// What the markers show.
pub struct Scene<'a> {
    /// Stamp and frame.
    pub header: Header,
    /// The plan's states.
    pub states: &'a [[f64; 3]],
    /// The robot's outline in its body frame (empty: no footprints drawn).
    pub footprint: &'a [[f64; 2]],
    /// The obstacles sent.
    pub obstacles: &'a Shapes,
    /// The plan step, seconds.
    pub step_s: f64,
}

/// The marker array of `scene`.
pub fn markers(scene: &Scene<'_>) -> MarkerArray {
    let plan: Vec<Point> = scene.states.iter().map(|s| point(s[0], s[1])).collect();
    let mut footprints = Vec::new();
    for s in scene.states {
        let (sin, cos) = s[2].sin_cos();
        let world: Vec<[f64; 2]> =
            scene.footprint.iter().map(|v| [s[0] + cos * v[0] - sin * v[1], s[1] + sin * v[0] + cos * v[1]]).collect();
        outline(&world, &mut footprints);
    }
    let mut obstacles = Vec::new();
    let mut predicted = Vec::new();
    for (p, m) in scene.obstacles.polygons.iter().zip(&scene.obstacles.motions) {
        outline(p, &mut obstacles);
        if *m != MotionWire::STATIC && predicted.len() < MAX_PREDICTED_POINTS {
            for k in 1..scene.states.len() {
                let t = k as f64 * scene.step_s;
                let moved: Vec<[f64; 2]> = p.iter().map(|v| [v[0] + m.vx * t, v[1] + m.vy * t]).collect();
                outline(&moved, &mut predicted);
            }
        }
    }
    let layers = [
        ("plan", Marker::LINE_STRIP, plan, rgba(0.1, 0.6, 1.0)),
        ("footprint", Marker::LINE_LIST, footprints, rgba(0.1, 0.8, 0.3)),
        ("obstacles", Marker::LINE_LIST, obstacles, rgba(0.9, 0.2, 0.2)),
        ("predicted", Marker::LINE_LIST, predicted, rgba(1.0, 0.6, 0.0)),
    ];
    let markers = layers
        .into_iter()
        .map(|(ns, kind, points, color)| Marker {
            header: scene.header.clone(),
            ns: ns.into(),
            id: 0,
            kind,
            action: Marker::ADD,
            scale: Vector3 { x: 0.03, ..Vector3::default() },
            color,
            points,
            ..Marker::default()
        })
        .collect();
    MarkerArray { markers }
}

fn point(x: f64, y: f64) -> Point {
    Point { x, y, z: 0.0 }
}

fn rgba(r: f32, g: f32, b: f32) -> ColorRGBA {
    ColorRGBA { r, g, b, a: 1.0 }
}

/// Appends the closed outline of `polygon` as line-list pairs.
fn outline(polygon: &[[f64; 2]], out: &mut Vec<Point>) {
    for (i, a) in polygon.iter().enumerate() {
        let b = polygon[(i + 1) % polygon.len()];
        out.push(point(a[0], a[1]));
        out.push(point(b[0], b[1]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn movers_get_one_predicted_outline_per_step_and_still_obstacles_none() {
        let square = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let shapes =
            Shapes::moving(vec![square.clone(), square], vec![MotionWire::STATIC, MotionWire::velocity(1.0, 0.0)]);
        let states = [[0.0, 0.0, 0.0], [0.2, 0.0, 0.0], [0.4, 0.0, 0.0]];
        let footprint = [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]];
        let scene = Scene {
            header: Header::at(1, "map"),
            states: &states,
            footprint: &footprint,
            obstacles: &shapes,
            step_s: 0.2,
        };
        let m = markers(&scene);
        let by = |ns: &str| m.markers.iter().find(|k| k.ns == ns).unwrap().points.clone();
        assert_eq!(by("plan").len(), 3);
        assert_eq!(by("footprint").len(), 3 * 8);
        assert_eq!(by("obstacles").len(), 2 * 8);
        let predicted = by("predicted");
        assert_eq!(predicted.len(), 2 * 8);
        assert!((predicted[8].x - 0.4).abs() < 1e-12, "the second step is 0.4 s ahead: {:?}", predicted[8]);
    }
}
