//! The site's lanes: the centre lines movers drive along (a factory's marked forklift and cart
//! lanes), and the turns a mover on one may take ahead of it.
//!
//! A mover's measured velocity says where it goes while it drives straight; it cannot say that
//! a cart will turn off into a side lane where the robot is passing it. A lane map can: a mover
//! on a lane may turn onto any lane that meets it ahead, either way, or follow its own lane round
//! a bend. [`LaneMap::turns_ahead`] lists those turns; the planner predicts each as one more track of the
//! mover beside the straight-on one (`ObstacleTrack::turning`), and keeps clear of all of them.
//!
//! Decisions, each a bound on what is predicted:
//! - a mover is on a lane when its centroid is within [`CAPTURE_M`] of the lane's centre line
//!   and its heading within [`ALIGN_RAD`] of it (either way along it), at [`MIN_SPEED_MPS`] or
//!   faster; a mover on none is predicted straight on only;
//! - a turn's corner is where the mover's centroid is when it reaches the junction, keeping its
//!   offset from the centre line; it drives there in a straight line;
//! - a direction within [`ALIGN_RAD`] of straight on (or of straight back) is no turn: the
//!   straight-on prediction stands for it;
//! - one turn per prediction: a turned mover is carried straight along its new lane, and a
//!   walk ahead ends where its own lane bends by more than [`ALIGN_RAD`] from the mover's
//!   heading (that bend is a turn), at the lane's end (what a mover does there, stop or turn
//!   round, is not predicted), or after [`MAX_WALK`] segments;
//! - at most [`MAX_TURNS`] turns per mover, the nearest first.

use crate::model::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// How far from a lane's centre line a mover's centroid may be and still be on it, metres.
pub const CAPTURE_M: f64 = 0.5;

/// How far a mover's heading may be from its lane's direction, radians (20 degrees); a turn
/// within this of straight on (or of straight back) is not a turn.
pub const ALIGN_RAD: f64 = 0.35;

/// Below this speed a mover is not taken to be driving along a lane, m/s.
pub const MIN_SPEED_MPS: f64 = 0.05;

/// The most turns predicted per mover.
pub const MAX_TURNS: usize = 4;

/// The most segments of its own lane walked ahead of a mover.
pub const MAX_WALK: usize = 64;

/// One lane: a centre line driven either way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Lane {
    /// Name, for reports.
    pub name: String,
    /// The centre line's points, at least two, consecutive ones distinct.
    #[schemars(with = "Vec<[f64; 2]>")] // nalgebra writes a vector as [x, y]
    pub path: Vec<Vec2>,
}

/// A turn a mover may take: it drives in a straight line to `corner` (where its centroid is at
/// the junction), then on in `direction` (a unit vector) at the same speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn {
    /// Distance along its lane to the junction, metres (at least 0).
    pub after_m: f64,
    /// The mover's centroid at the junction.
    pub corner: Vec2,
    /// Direction after the turn, unit.
    pub direction: Vec2,
}

/// Where a mover is on a lane: the lane, the segment, how far along the segment (as driven) its
/// centroid projects, which way along the lane it drives (+1 towards the last point), and its
/// centroid's offset from the centre line.
struct OnLane {
    lane: usize,
    segment: usize,
    along: f64,
    sense: f64,
    offset: Vec2,
}

/// The turns found so far on one walk, and what each new one is measured against.
struct Walk {
    heading: Vec2,
    offset: Vec2,
    turns: Vec<Turn>,
}

/// The lanes with each one's bounding box: built once per replan, asked once per mover.
pub struct LaneMap<'a> {
    lanes: &'a [Lane],
    boxes: Vec<(Vec2, Vec2)>,
}

impl<'a> LaneMap<'a> {
    /// The map of `lanes`.
    pub fn new(lanes: &'a [Lane]) -> Self {
        Self { lanes, boxes: lanes.iter().map(|l| bounding_box(&l.path)).collect() }
    }

    /// The turns a mover at `position` driving at `velocity` may take within `reach_m` metres
    /// along its lane, nearest first, at most [`MAX_TURNS`]; none when it is on no lane.
    pub fn turns_ahead(&self, position: Vec2, velocity: Vec2, reach_m: f64) -> Vec<Turn> {
        let speed = velocity.norm();
        if !(speed >= MIN_SPEED_MPS && speed.is_finite() && reach_m.is_finite() && reach_m > 0.0) {
            return Vec::new();
        }
        let heading = velocity / speed;
        let Some(on) = on_lane(self.lanes, position, heading) else { return Vec::new() };
        let Some(own) = self.lanes.get(on.lane).map(|l| l.path.as_slice()) else { return Vec::new() };
        let mut walk = Walk { heading, offset: on.offset, turns: Vec::new() };
        let (mut walked, mut segment, mut from) = (0.0, on.segment, on.along);
        for _ in 0..MAX_WALK {
            let Some((a, b)) = segment_ends(own, segment, on.sense).filter(|(a, b)| has_length(b - a)) else { break };
            let length = (b - a).norm();
            let start = a + (b - a) / length * from;
            crossings(self.lanes, &self.boxes, on.lane, (start, b), walked, &mut walk);
            walked += length - from;
            let next = if on.sense > 0.0 { segment.checked_add(1) } else { segment.checked_sub(1) };
            let Some((c, d)) = next.and_then(|n| segment_ends(own, n, on.sense)).filter(|(c, d)| has_length(d - c))
            else {
                break;
            };
            let next_dir = (d - c) / (d - c).norm();
            if walked > reach_m {
                break;
            }
            if next_dir.dot(&heading) < ALIGN_RAD.cos() {
                // Its own lane bends away from the heading here: following it is a turn.
                walk.push(walked, c, next_dir);
                break;
            }
            (segment, from) = (next.unwrap_or(segment), 0.0);
        }
        let mut turns = walk.turns;
        turns.retain(|t| t.after_m <= reach_m);
        turns.sort_by(|p, q| p.after_m.total_cmp(&q.after_m));
        turns.truncate(MAX_TURNS);
        turns
    }
}

/// The lane segment nearest `position` that a mover heading `heading` drives along.
fn on_lane(lanes: &[Lane], position: Vec2, heading: Vec2) -> Option<OnLane> {
    let mut best: Option<(f64, OnLane)> = None;
    for (l, lane) in lanes.iter().enumerate() {
        for (s, w) in lane.path.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            if !has_length(b - a) {
                continue;
            }
            let length = (b - a).norm();
            let dir = (b - a) / length;
            let along = (position - a).dot(&dir);
            let lateral = cross(dir, position - a).abs();
            let aligned = heading.dot(&dir).abs() >= ALIGN_RAD.cos();
            if !(aligned && lateral <= CAPTURE_M && (0.0..=length).contains(&along)) {
                continue;
            }
            if best.as_ref().is_none_or(|(d, _)| lateral < *d) {
                let sense = heading.dot(&dir).signum();
                let offset = position - (a + dir * along);
                let along = if sense > 0.0 { along } else { length - along };
                best = Some((lateral, OnLane { lane: l, segment: s, along, sense, offset }));
            }
        }
    }
    best.map(|(_, on)| on)
}

/// Segment `i` of `path` as driven in `sense`: its first and last point.
fn segment_ends(path: &[Vec2], i: usize, sense: f64) -> Option<(Vec2, Vec2)> {
    let (a, b) = (*path.get(i)?, *path.get(i + 1)?);
    Some(if sense > 0.0 { (a, b) } else { (b, a) })
}

/// The turns onto the other lanes where they cross the stretch `(start, end)` of lane `own`,
/// `walked` metres ahead of the mover at `start`: into each the ways it goes from there (both
/// ways through it, one way at its end or at one of its vertices).
fn crossings(
    lanes: &[Lane],
    boxes: &[(Vec2, Vec2)],
    own: usize,
    (start, end): (Vec2, Vec2),
    walked: f64,
    walk: &mut Walk,
) {
    let stretch = end - start;
    let (lo, hi) = (start.inf(&end), start.sup(&end));
    for (l, lane) in lanes.iter().enumerate() {
        let apart = boxes.get(l).is_none_or(|(bl, bh)| bh.x < lo.x || bh.y < lo.y || bl.x > hi.x || bl.y > hi.y);
        if l == own || apart {
            continue;
        }
        for w in lane.path.windows(2) {
            let (c, d) = (w[0], w[1]);
            if !has_length(d - c) {
                continue;
            }
            let Some((t, u)) = intersection(start, stretch, c, d - c) else { continue };
            let dir = (d - c) / (d - c).norm();
            let (at, point) = (walked + t * stretch.norm(), start + stretch * t);
            if u < 1.0 - 1e-9 {
                walk.push(at, point, dir);
            }
            if u > 1e-9 {
                walk.push(at, point, -dir);
            }
        }
    }
}

/// The smallest box that holds `points`.
fn bounding_box(points: &[Vec2]) -> (Vec2, Vec2) {
    let inf = Vec2::new(f64::INFINITY, f64::INFINITY);
    points.iter().fold((inf, -inf), |(lo, hi), p| (lo.inf(p), hi.sup(p)))
}

/// `p + t r = q + u s` with `t, u` in `[0, 1]`; `None` for parallel or disjoint segments.
fn intersection(p: Vec2, r: Vec2, q: Vec2, s: Vec2) -> Option<(f64, f64)> {
    let denom = cross(r, s);
    if denom.is_nan() || denom.abs() <= 1e-12 {
        return None;
    }
    let t = cross(q - p, s) / denom;
    let u = cross(q - p, r) / denom;
    let inside = |x: f64| (-1e-9..=1.0 + 1e-9).contains(&x);
    (inside(t) && inside(u)).then_some((t.clamp(0.0, 1.0), u.clamp(0.0, 1.0)))
}

impl Walk {
    /// Adds the turn to `direction` at `junction` on the centre line, `after_m` ahead, unless it
    /// is straight on or straight back, or repeats one already listed there.
    fn push(&mut self, after_m: f64, junction: Vec2, direction: Vec2) {
        if direction.dot(&self.heading).abs() >= ALIGN_RAD.cos() {
            return;
        }
        let repeat = self
            .turns
            .iter()
            .any(|t| (t.after_m - after_m).abs() < 0.05 && t.direction.dot(&direction) > ALIGN_RAD.cos());
        if !repeat {
            self.turns.push(Turn { after_m: after_m.max(0.0), corner: junction + self.offset, direction });
        }
    }
}

/// Whether `v` has a length (false for zero and NaN).
fn has_length(v: Vec2) -> bool {
    v.norm() > 0.0
}

fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lane(points: &[[f64; 2]]) -> Lane {
        Lane { name: String::new(), path: points.iter().map(|p| Vec2::new(p[0], p[1])).collect() }
    }

    /// An aisle along y = 5 and a side lane across it at x = 9, both ways.
    fn junction() -> Vec<Lane> {
        vec![lane(&[[0.0, 5.0], [20.0, 5.0]]), lane(&[[9.0, 1.0], [9.0, 9.0]])]
    }

    #[test]
    fn a_cart_heading_for_a_crossing_may_turn_either_way_there() {
        let turns = LaneMap::new(&junction()).turns_ahead(Vec2::new(13.0, 5.2), Vec2::new(-0.5, 0.0), 5.0);
        assert_eq!(turns.len(), 2, "{turns:?}");
        for t in &turns {
            assert!((t.after_m - 4.0).abs() < 1e-9, "{t:?}");
            assert!(t.direction.x.abs() < 1e-12 && (t.direction.y.abs() - 1.0).abs() < 1e-12);
        }
        assert!(turns[0].direction.y * turns[1].direction.y < 0.0, "one north, one south");
    }

    #[test]
    fn a_crossing_beyond_reach_or_behind_is_no_turn() {
        assert!(LaneMap::new(&junction()).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(-0.5, 0.0), 3.9).is_empty());
        assert!(LaneMap::new(&junction()).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(0.5, 0.0), 20.0).is_empty());
    }

    #[test]
    fn a_mover_off_every_lane_or_across_it_or_standing_has_no_turns() {
        let lanes = junction();
        assert!(
            LaneMap::new(&lanes).turns_ahead(Vec2::new(13.0, 5.6), Vec2::new(-0.5, 0.0), 5.0).is_empty(),
            "0.6 m off"
        );
        assert!(
            LaneMap::new(&lanes).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(-0.3, 0.3), 5.0).is_empty(),
            "45 degrees"
        );
        assert!(
            LaneMap::new(&lanes).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(-0.01, 0.0), 5.0).is_empty(),
            "standing"
        );
        assert!(LaneMap::new(&lanes).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(f64::NAN, 0.0), 5.0).is_empty());
    }

    #[test]
    fn a_side_lane_that_ends_at_the_aisle_turns_one_way_only() {
        let lanes = vec![lane(&[[0.0, 5.0], [20.0, 5.0]]), lane(&[[9.0, 5.0], [9.0, 1.0]])];
        let turns = LaneMap::new(&lanes).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(-0.5, 0.0), 5.0);
        assert_eq!(turns.len(), 1, "{turns:?}");
        assert!((turns[0].direction - Vec2::new(0.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn a_bend_of_its_own_lane_is_a_turn_and_ends_the_walk() {
        // The lane bends south at x = 9; a crossing lane beyond the bend is not reached.
        let lanes = vec![lane(&[[20.0, 5.0], [9.0, 5.0], [9.0, 0.0]]), lane(&[[5.0, 3.0], [12.0, 3.0]])];
        let turns = LaneMap::new(&lanes).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(-0.5, 0.0), 10.0);
        assert_eq!(turns.len(), 1, "{turns:?}");
        assert!((turns[0].after_m - 4.0).abs() < 1e-9);
        assert!((turns[0].direction - Vec2::new(0.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn a_mover_driving_against_the_lanes_order_walks_it_backwards() {
        let lanes = vec![lane(&[[0.0, 5.0], [9.0, 5.0], [20.0, 5.0]]), lane(&[[3.0, 1.0], [3.0, 9.0]])];
        let turns = LaneMap::new(&lanes).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(-1.0, 0.0), 12.0);
        assert_eq!(turns.len(), 2, "through the straight vertex at x = 9 to the crossing at x = 3: {turns:?}");
        assert!((turns[0].after_m - 10.0).abs() < 1e-9);
    }

    #[test]
    fn the_corner_keeps_the_movers_offset_from_the_centre_line() {
        // 0.3 m north of the aisle's centre line, heading 0.3 rad off it (south-west).
        let v = Vec2::new(-0.5 * 0.3f64.cos(), -0.5 * 0.3f64.sin());
        let turns = LaneMap::new(&junction()).turns_ahead(Vec2::new(13.0, 5.3), v, 5.0);
        assert_eq!(turns.len(), 2, "{turns:?}");
        for t in &turns {
            assert!((t.corner - Vec2::new(9.0, 5.3)).norm() < 1e-12, "{t:?}");
        }
    }

    #[test]
    fn at_another_lanes_vertex_only_the_ways_it_goes_from_there_are_turns() {
        // The side lane comes up from the south and bends north-east at the aisle.
        let lanes = vec![lane(&[[0.0, 5.0], [20.0, 5.0]]), lane(&[[9.0, 1.0], [9.0, 5.0], [12.0, 9.0]])];
        let turns = LaneMap::new(&lanes).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(-0.5, 0.0), 5.0);
        let dirs: Vec<Vec2> = turns.iter().map(|t| t.direction).collect();
        assert_eq!(dirs.len(), 2, "{turns:?}");
        assert!(dirs.iter().any(|d| (d - Vec2::new(0.0, -1.0)).norm() < 1e-12), "back down the first leg");
        assert!(dirs.iter().any(|d| (d - Vec2::new(0.6, 0.8)).norm() < 1e-12), "on along the second");
    }

    #[test]
    fn a_gentle_bend_is_followed_and_a_sharp_one_is_a_turn() {
        // 0.1 rad at x = 11, followed 8 m on: the crossing at x = 4 is reached.
        let gentle = vec![
            lane(&[[20.0, 5.0], [11.0, 5.0], [11.0 - 8.0 * 0.1f64.cos(), 5.0 - 8.0 * 0.1f64.sin()]]),
            lane(&[[4.0, 1.0], [4.0, 9.0]]),
        ];
        let turns = LaneMap::new(&gentle).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(-1.0, 0.0), 12.0);
        assert!(!turns.is_empty() && turns.iter().all(|t| t.after_m > 9.0), "{turns:?}");
        let sharp = vec![lane(&[[20.0, 5.0], [11.0, 5.0], [11.0 - 8.0 * 0.5f64.cos(), 5.0 - 8.0 * 0.5f64.sin()]])];
        let turns = LaneMap::new(&sharp).turns_ahead(Vec2::new(13.0, 5.0), Vec2::new(-1.0, 0.0), 12.0);
        assert_eq!(turns.len(), 1, "0.5 rad at x = 11: {turns:?}");
        assert!((turns[0].after_m - 2.0).abs() < 1e-12 && (turns[0].corner - Vec2::new(11.0, 5.0)).norm() < 1e-12);
    }
}
