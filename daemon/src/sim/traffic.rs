//! Random timed traffic on a factory aisle: the scenes of the movers' campaign (`campaign.rs`).
//!
//! Every scene is the same aisle: the robot of `factory-traffic` (a unicycle, 0.6 m x 0.4 m,
//! speed [0, 1] m/s, or [-0.5, 1] m/s on odd seeds: robots with and without reverse) drives from
//! (1, 5) to (19, 5) past the factory's two sensors. Static boxes stand off a 1.6 m corridor
//! around y = 5 and off every mover's lane, so that the static world is easy and what a run
//! shows is the traffic. The movers of a class, each timed against the robot's arrival at its
//! lane (driving at the nominal 0.8 m/s) with a random offset of a few seconds, so some meet it
//! early, some late and some exactly:
//!
//! - `crossing`: a person (an octagon, 0.25 to 0.35 m) crosses the aisle once at 0.8 to 1.6 m/s,
//!   with uncertainty growth and noise on the velocity the planner is told;
//! - `shuttle`: a forklift (1 m x 2 m) shuttles across the aisle between y = 1.2 and 8.8 m at 0.8
//!   to 1.4 m/s, without end;
//! - `delayed`: a forklift stands beside the aisle, then starts across it once, timed to the
//!   robot's arrival;
//! - `head-on`: a cart (0.8 m x 0.5 m) comes down the aisle towards the robot at 0.3 to 0.6 m/s
//!   and turns off it into a side lane;
//! - `mixed`: two or three movers of the classes above at once;
//! - `close-call`: a person steps out 1.2 to 2.5 m from the aisle's centre (from behind a box,
//!   as it were) at 0.8 to 1.8 m/s, timed within 1.5 s of the robot's arrival: little time to
//!   react, and some of these are unavoidable for this robot;
//! - `clutter`: no movers, and the static world is what is hard: one or two walls across the
//!   aisle, each with one gap from 0.5 m (narrower than the robot can pass) to 1.3 m, possibly
//!   tilted, and boxes anywhere off the start, the goal and the sensors. The world has no outer
//!   wall, so the way round a wall's end always exists; what this class shows is whether a
//!   planner that cannot pass a gap finds the way round (issue 28, item 9).
//!
//! A scene is written as a scenario file (TOML), so that every run of the campaign can be
//! replayed with `cldnav sim --scenario FILE`. The draws are fixed by the class and the seed.

use std::fmt::Write;

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

use crate::model::geometry::Vec2;

/// A class of random traffic (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrafficClass {
    /// A person crossing once.
    Crossing,
    /// A forklift shuttling across the aisle.
    Shuttle,
    /// A forklift that waits beside the aisle, then crosses it.
    Delayed,
    /// A cart coming head-on down the aisle that turns off it.
    HeadOn,
    /// Two or three movers of the other classes.
    Mixed,
    /// A person stepping out close to the aisle, timed to the robot.
    CloseCall,
    /// No movers: walls with gaps across the aisle, and boxes.
    Clutter,
}

impl TrafficClass {
    /// Every class, in report order.
    pub const ALL: [TrafficClass; 7] = [
        TrafficClass::Crossing,
        TrafficClass::Shuttle,
        TrafficClass::Delayed,
        TrafficClass::HeadOn,
        TrafficClass::Mixed,
        TrafficClass::CloseCall,
        TrafficClass::Clutter,
    ];

    /// The name the command line and the reports use.
    pub fn name(self) -> &'static str {
        match self {
            TrafficClass::Crossing => "crossing",
            TrafficClass::Shuttle => "shuttle",
            TrafficClass::Delayed => "delayed",
            TrafficClass::HeadOn => "head-on",
            TrafficClass::Mixed => "mixed",
            TrafficClass::CloseCall => "close-call",
            TrafficClass::Clutter => "clutter",
        }
    }

    /// The class of a name.
    pub fn parse(s: &str) -> Option<TrafficClass> {
        Self::ALL.into_iter().find(|c| c.name() == s)
    }
}

/// The aisle's centre line, the robot's start and goal x, and the corridor kept free of statics.
const AISLE_Y: f64 = 5.0;
const START_X: f64 = 1.0;
const GOAL_X: f64 = 19.0;
const CORRIDOR_HALF_M: f64 = 0.8;
/// The robot's speed when it is timed against (nominal speed), and its start-up, seconds.
const TIMING_SPEED: f64 = 0.8;
const TIMING_LAG_S: f64 = 0.5;
/// The sensors' positions (the factory's).
const SENSORS: [[f64; 2]; 2] = [[7.0, 8.6], [12.0, 1.2]];

/// A mover as drawn: its vertices at time 0 and its motion table.
struct Drawn {
    name: String,
    vertices: Vec<Vec2>,
    motion: String,
    /// The x-interval of the lane it crosses the aisle in, if it does (kept free of statics).
    lane: Option<(f64, f64)>,
    /// The site's lanes it drives on, as the scene's `[[lanes]]` (name, centre line).
    lanes: Vec<(String, [Vec2; 2])>,
}

/// The scenario file of one scene: `class` drawn with `seed`.
pub fn scene_toml(class: TrafficClass, seed: u64) -> String {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ class as u64);
    let reverse = seed % 2 == 1;
    let (movers, statics) = match class {
        TrafficClass::Clutter => (Vec::new(), draw_clutter(&mut rng)),
        _ => {
            let movers = draw_movers(class, &mut rng);
            let statics = draw_statics(&movers, &mut rng);
            (movers, statics)
        }
    };
    let mut s = header(class, seed, reverse);
    for (k, v) in statics.iter().enumerate() {
        let _ = write!(s, "\n[[obstacles]]\nname = \"box{k}\"\nvertices = {}\n", vertices(v));
    }
    for m in &movers {
        let _ = write!(s, "\n[[obstacles]]\nname = \"{}\"\nvertices = {}\n{}", m.name, vertices(&m.vertices), m.motion);
    }
    let decoys = if movers.iter().any(|m| !m.lanes.is_empty()) {
        decoy_lanes(class, seed, &movers, &statics)
    } else {
        Vec::new()
    };
    for (name, path) in movers.iter().flat_map(|m| &m.lanes).chain(&decoys) {
        let _ = write!(s, "\n[[lanes]]\nname = \"{name}\"\npath = {}\n", vertices(path));
    }
    s.push_str(TAIL);
    s
}

fn draw_movers(class: TrafficClass, rng: &mut Xoshiro256PlusPlus) -> Vec<Drawn> {
    let one = |c: TrafficClass, rng: &mut Xoshiro256PlusPlus, k: usize| match c {
        TrafficClass::Crossing => crossing(rng, k, (3.5, 4.5), (0.8, 1.6), 2.5),
        TrafficClass::CloseCall => crossing(rng, k, (1.2, 2.5), (0.8, 1.8), 1.5),
        TrafficClass::Shuttle => shuttle(rng, k),
        TrafficClass::Delayed => delayed(rng, k),
        _ => head_on(rng, k),
    };
    match class {
        TrafficClass::Mixed => {
            let n = rng.random_range(2..=3);
            let kinds = [TrafficClass::Crossing, TrafficClass::Shuttle, TrafficClass::Delayed, TrafficClass::HeadOn];
            let mut out: Vec<Drawn> = Vec::with_capacity(n);
            while out.len() < n {
                let c = kinds[rng.random_range(0..kinds.len())];
                let m = one(c, rng, out.len());
                // Two lanes closer than 2.5 m would put one mover through the other.
                let apart = |a: &Drawn| match (a.lane, m.lane) {
                    (Some(p), Some(q)) => (0.5 * (p.0 + p.1) - 0.5 * (q.0 + q.1)).abs() > 2.5,
                    _ => true,
                };
                let head_ons = out.iter().chain([&m]).filter(|d| d.name.starts_with("cart")).count();
                if out.iter().all(apart) && head_ons <= 1 {
                    out.push(m);
                }
            }
            out
        }
        c => vec![one(c, rng, 0)],
    }
}

/// When the robot, driving at the timing speed, reaches `x`, seconds.
fn robot_at(x: f64) -> f64 {
    (x - START_X) / TIMING_SPEED + TIMING_LAG_S
}

/// A start delay that brings a mover `distance` metres from the aisle at `speed` to the aisle
/// `offset` seconds after the robot reaches `x` (at least 0).
fn timed(x: f64, distance: f64, speed: f64, offset: f64) -> f64 {
    (robot_at(x) + offset - distance / speed).max(0.0)
}

/// A person crossing once at `x`, starting `from` metres from the aisle's centre at `speed`,
/// timed within `offset` seconds of the robot.
fn crossing(rng: &mut Xoshiro256PlusPlus, k: usize, from: (f64, f64), speed: (f64, f64), offset: f64) -> Drawn {
    let x = rng.random_range(4.0..16.0);
    let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
    let (from, to) = (AISLE_Y + side * rng.random_range(from.0..from.1), AISLE_Y - side * rng.random_range(3.5..5.0));
    let speed = rng.random_range(speed.0..speed.1);
    let r = rng.random_range(0.25..0.35);
    let delay = timed(x, (from - AISLE_Y).abs(), speed, rng.random_range(-offset..offset));
    let growth = rng.random_range(0.1..0.3);
    let noise = rng.random_range(0.0..0.05);
    let octagon = (0..8)
        .map(|i| {
            let a = i as f64 * std::f64::consts::FRAC_PI_4;
            Vec2::new(x + r * a.cos(), from + r * a.sin())
        })
        .collect();
    Drawn {
        name: format!("person{k}"),
        vertices: octagon,
        motion: motion_table(
            &[Vec2::new(x, to)],
            speed,
            "once",
            delay,
            &format!("growth = {growth:.3}\nvelocity_noise = {noise:.3}\n"),
        ),
        lane: Some((x - r, x + r)),
        lanes: Vec::new(),
    }
}

fn shuttle(rng: &mut Xoshiro256PlusPlus, k: usize) -> Drawn {
    let x = rng.random_range(4.0..16.0);
    let (from, to) = if rng.random::<bool>() { (1.2, 8.8) } else { (8.8, 1.2) };
    let speed = rng.random_range(0.8..1.4);
    let delay = rng.random_range(0.0..4.0);
    Drawn {
        name: format!("shuttle{k}"),
        vertices: rectangle(Vec2::new(x, from), 0.5, 1.0),
        motion: motion_table(&[Vec2::new(x, to)], speed, "back_and_forth", delay, ""),
        lane: Some((x - 0.5, x + 0.5)),
        lanes: vec![cross_lane(format!("shuttle{k}-lane"), x)],
    }
}

fn delayed(rng: &mut Xoshiro256PlusPlus, k: usize) -> Drawn {
    let x = rng.random_range(4.0..16.0);
    let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
    let from = AISLE_Y + side * rng.random_range(2.8..3.8);
    let to = AISLE_Y - side * 4.2;
    let speed = rng.random_range(0.6..1.2);
    let delay = timed(x, (from - AISLE_Y).abs(), speed, rng.random_range(-3.0..1.5));
    Drawn {
        name: format!("forklift{k}"),
        vertices: rectangle(Vec2::new(x, from), 0.5, 1.0),
        motion: motion_table(&[Vec2::new(x, to)], speed, "once", delay, ""),
        lane: Some((x - 0.5, x + 0.5)),
        lanes: vec![cross_lane(format!("forklift{k}-lane"), x)],
    }
}

fn head_on(rng: &mut Xoshiro256PlusPlus, k: usize) -> Drawn {
    let x0 = rng.random_range(12.0..18.0);
    let y = AISLE_Y + rng.random_range(-0.4..0.4);
    let turn = rng.random_range(4.0..(x0 - 3.0));
    let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
    let speed = rng.random_range(0.3..0.6);
    let delay = rng.random_range(0.0..6.0);
    Drawn {
        name: format!("cart{k}"),
        vertices: rectangle(Vec2::new(x0, y), 0.4, 0.25),
        motion: motion_table(&[Vec2::new(turn, y), Vec2::new(turn, AISLE_Y + side * 4.0)], speed, "once", delay, ""),
        lane: Some((turn - 0.4, turn + 0.4)),
        lanes: vec![
            (format!("cart{k}-aisle"), [Vec2::new(0.0, y), Vec2::new(20.0, y)]),
            cross_lane(format!("cart{k}-side"), turn),
        ],
    }
}

/// A lane across the aisle at `x`, from one side of the hall to the other: a mover on it may
/// turn either way where it meets another.
fn cross_lane(name: String, x: f64) -> (String, [Vec2; 2]) {
    (name, [Vec2::new(x, AISLE_Y - 4.2), Vec2::new(x, AISLE_Y + 4.2)])
}

/// Two lanes across the aisle that no mover takes, so that a lane map offers a cart more turns
/// than it takes: each at least 1.5 m from every mover's lane and clear of every box by 0.5 m
/// (fewer when 50 draws do not find the room). Drawn from a generator of their own, so that the
/// scene's traffic and boxes are those drawn before the lanes were written.
fn decoy_lanes(class: TrafficClass, seed: u64, movers: &[Drawn], statics: &[Vec<Vec2>]) -> Vec<(String, [Vec2; 2])> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ 0x1A4E ^ class as u64);
    let mut xs: Vec<f64> = movers.iter().filter_map(|m| m.lane).map(|(a, b)| 0.5 * (a + b)).collect();
    let taken = xs.len();
    for _ in 0..50 {
        if xs.len() == taken + 2 {
            break;
        }
        let x = rng.random_range(3.0..17.0);
        let clear_of_boxes = statics.iter().all(|b| b.iter().all(|v| v.x < x - 0.5) || b.iter().all(|v| v.x > x + 0.5));
        if clear_of_boxes && xs.iter().all(|o| (o - x).abs() >= 1.5) {
            xs.push(x);
        }
    }
    xs[taken..].iter().enumerate().map(|(k, &x)| cross_lane(format!("lane{k}"), x)).collect()
}

/// Four to seven static boxes beside the corridor, off every mover's lane (and its start), off
/// the sensors, apart from each other.
fn draw_statics(movers: &[Drawn], rng: &mut Xoshiro256PlusPlus) -> Vec<Vec<Vec2>> {
    let n = rng.random_range(4..=7);
    let mut out: Vec<(Vec2, f64, f64)> = Vec::new();
    for _ in 0..200 {
        if out.len() == n {
            break;
        }
        let (hx, hy) = (rng.random_range(0.3..0.8), rng.random_range(0.3..0.8));
        let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
        let gap = rng.random_range(0.0..2.0);
        let c = Vec2::new(rng.random_range(2.5..17.5), AISLE_Y + side * (CORRIDOR_HALF_M + hy + gap));
        let off_lanes = movers.iter().filter_map(|m| m.lane).all(|(a, b)| c.x + hx < a - 0.5 || c.x - hx > b + 0.5);
        let off_starts = movers
            .iter()
            .all(|m| m.vertices.iter().all(|v| (v.x - c.x).abs() > hx + 0.5 || (v.y - c.y).abs() > hy + 0.5));
        let off_sensors = SENSORS.iter().all(|p| (p[0] - c.x).abs() > hx + 0.5 || (p[1] - c.y).abs() > hy + 0.5);
        let apart =
            out.iter().all(|(d, ex, ey)| (d.x - c.x).abs() > hx + ex + 0.6 || (d.y - c.y).abs() > hy + ey + 0.6);
        if off_lanes && off_starts && off_sensors && apart {
            out.push((c, hx, hy));
        }
    }
    out.into_iter().map(|(c, hx, hy)| rectangle(c, hx, hy)).collect()
}

/// The static world of `clutter`: one or two walls across the aisle (0.3 m thick, each with one
/// gap of 0.5 to 1.3 m somewhere within 2 m of the aisle's centre, reaching 2 to 5 m beyond the
/// gap on either side, tilted by up to 0.4 rad), then two to five boxes; all of it off the
/// start, the goal and the sensors, and the boxes off the gaps.
fn draw_clutter(rng: &mut Xoshiro256PlusPlus) -> Vec<Vec<Vec2>> {
    let walls = rng.random_range(1..=2);
    let mut out = Vec::new();
    let mut gaps: Vec<Vec2> = Vec::new();
    let mut xs: Vec<f64> = Vec::new();
    while xs.len() < walls {
        let x = rng.random_range(5.0..15.0);
        if xs.iter().all(|other| (other - x).abs() > 3.0) {
            xs.push(x);
        }
    }
    let sensors: Vec<Vec<Vec2>> = SENSORS.iter().map(|p| rectangle(Vec2::new(p[0], p[1]), 0.2, 0.2)).collect();
    for x in xs {
        // A wall piece over a sensor is drawn again (the scenario refuses it).
        for _ in 0..50 {
            let gap = rng.random_range(0.5..1.3);
            let centre = Vec2::new(x, AISLE_Y + rng.random_range(-2.0..2.0));
            let tilt: f64 = rng.random_range(-0.4..0.4);
            let along = Vec2::new(-tilt.sin(), tilt.cos());
            let pieces: Vec<Vec<Vec2>> = [1.0, -1.0]
                .into_iter()
                .map(|side| {
                    let length = rng.random_range(2.0..5.0);
                    rotated(centre + along * (side * (0.5 * gap + 0.5 * length)), 0.15, 0.5 * length, tilt)
                })
                .collect();
            if pieces.iter().all(|w| sensors.iter().all(|s| !overlaps(w, s, 0.3))) {
                out.extend(pieces);
                gaps.push(centre);
                break;
            }
        }
    }
    let boxes = rng.random_range(2..=5);
    let keep_off: Vec<Vec2> = [Vec2::new(START_X, AISLE_Y), Vec2::new(GOAL_X, AISLE_Y)]
        .into_iter()
        .chain(SENSORS.iter().map(|p| Vec2::new(p[0], p[1])))
        .collect();
    let mut placed = 0;
    for _ in 0..200 {
        if placed == boxes {
            break;
        }
        let (hx, hy) = (rng.random_range(0.3..0.8), rng.random_range(0.3..0.8));
        let c = Vec2::new(rng.random_range(2.5..17.5), AISLE_Y + rng.random_range(-3.0..3.0));
        let off_points = keep_off.iter().all(|p| (p.x - c.x).abs() > hx + 1.0 || (p.y - c.y).abs() > hy + 1.0);
        let off_gaps = gaps.iter().all(|g| (g - c).norm() > hx.max(hy) * 1.5 + 1.5);
        let box_vertices = rectangle(c, hx, hy);
        let off_walls = out.iter().all(|w: &Vec<Vec2>| !overlaps(w, &box_vertices, 0.6));
        if off_points && off_gaps && off_walls {
            out.push(box_vertices);
            placed += 1;
        }
    }
    out
}

/// The rectangle of half extents `hx`, `hy` about `c`, turned by `angle`.
fn rotated(c: Vec2, hx: f64, hy: f64, angle: f64) -> Vec<Vec2> {
    let (s, co) = angle.sin_cos();
    rectangle(Vec2::zeros(), hx, hy)
        .into_iter()
        .map(|v| c + Vec2::new(co * v.x - s * v.y, s * v.x + co * v.y))
        .collect()
}

/// Whether two polygons' bounding boxes come within `gap` of each other.
fn overlaps(a: &[Vec2], b: &[Vec2], gap: f64) -> bool {
    let bounds = |p: &[Vec2]| {
        p.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |m, v| {
            [m[0].min(v.x), m[1].min(v.y), m[2].max(v.x), m[3].max(v.y)]
        })
    };
    let (p, q) = (bounds(a), bounds(b));
    p[0] - gap < q[2] && q[0] - gap < p[2] && p[1] - gap < q[3] && q[1] - gap < p[3]
}

/// A mover's `[obstacles.motion]` table: a path driven at `speed` per `mode` after `delay`, and
/// `extra` lines.
fn motion_table(path: &[Vec2], speed: f64, mode: &str, delay: f64, extra: &str) -> String {
    format!(
        "[obstacles.motion]\npath = {}\nspeed = {speed:.3}\nmode = \"{mode}\"\nstart_delay_s = {delay:.3}\n{extra}",
        vertices(path)
    )
}

fn rectangle(c: Vec2, hx: f64, hy: f64) -> Vec<Vec2> {
    vec![
        Vec2::new(c.x - hx, c.y - hy),
        Vec2::new(c.x + hx, c.y - hy),
        Vec2::new(c.x + hx, c.y + hy),
        Vec2::new(c.x - hx, c.y + hy),
    ]
}

fn vertices(v: &[Vec2]) -> String {
    let points: Vec<String> = v.iter().map(|p| format!("[{:.3}, {:.3}]", p.x, p.y)).collect();
    format!("[{}]", points.join(", "))
}

fn header(class: TrafficClass, seed: u64, reverse: bool) -> String {
    let speed = if reverse { "[-0.5, 1.0]" } else { "[0.0, 1.0]" };
    format!(
        "# Random traffic: class {class}, seed {seed} (`cldnav campaign`, sim/traffic.rs).\nname = \
         \"traffic-{class}-{seed}\"\nseed = {seed}\n\n[robot]\nkinematics = \"unicycle\"\nfootprint = [[-0.3, -0.2], \
         [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]]\nspeed = {speed}\nturn = [-1.5, 1.5]\nacceleration = 1.0\nturn_rate = \
         3.0\nnominal_speed = 0.8\n\n[planner]\nhorizon = 20\nstep_s = 0.2\nd_min = 0.1\nd_max = 0.5\n\n[mission]\nstart \
         = [{START_X}, {AISLE_Y}, 0.0]\ngoal = [{GOAL_X}, {AISLE_Y}]\ngoal_tolerance = 0.3\nscheme = \"cld\"\n\n\
         [channel]\nnoise_dbm = -70.0\nbandwidth_hz = 1.0e5\nantennas = 16\n",
        class = class.name()
    )
}

const TAIL: &str = r#"
[[models]]
name = "cnn"
a = 1.718
b = 0.3781
historical_samples = 100
bits_per_sample = 2.0e4

[[models]]
name = "svm"
a = 4.55
b = 0.7268
historical_samples = 100
bits_per_sample = 2.0e4

[[sensors]]
name = "s1"
position = [7.0, 8.6]
power_w = 0.02
model = "cnn"
loss = { beta_db = -30.0, alpha = 2.2 }

[[sensors]]
name = "s2"
position = [12.0, 1.2]
power_w = 0.02
model = "svm"
loss = { beta_db = -30.0, alpha = 2.2 }
"#;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// Every class draws valid scenes on many seeds, the same scene for the same seed, movers
    /// clear of the robot's start, and statics off the corridor (except in `clutter`, which has
    /// no movers).
    #[test]
    fn every_class_draws_valid_scenes() {
        for class in TrafficClass::ALL {
            for seed in 0..40 {
                let text = scene_toml(class, seed);
                assert_eq!(text, scene_toml(class, seed), "deterministic");
                let sc = Scenario::from_toml(&text).unwrap_or_else(|e| panic!("{class:?} {seed}: {e}\n{text}"));
                let clutter = class == TrafficClass::Clutter;
                assert_eq!(sc.movers.iter().any(Option::is_some), !clutter, "{class:?} {seed}: movers");
                let start = crate::sim::world::World::new(&sc).clearance(&sc.start, 0.0);
                assert!(start > 0.5, "{class:?} {seed}: the start is {start} m from an obstacle");
                for (o, m) in sc.obstacles.iter().zip(&sc.movers) {
                    if m.is_none() && !clutter {
                        let near = o.vertices().iter().map(|v| (v.y - AISLE_Y).abs()).fold(f64::INFINITY, f64::min);
                        assert!(near >= CORRIDOR_HALF_M - 1e-9, "{class:?} {seed}: a static box in the corridor");
                    }
                }
                assert_eq!(sc.mission.robot.limits.min[0] < 0.0, seed % 2 == 1);
            }
        }
    }
}
