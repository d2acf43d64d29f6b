//! Which obstacles of a snapshot can matter within the horizon, found with arithmetic on
//! bounding circles before any exact query, prediction or pairwise comparison: a site map with
//! 10,000 racks costs a replan one pass over them, not 10,000 predictions and a quadratic search
//! for repeats.
//!
//! An obstacle is *out of reach* when a lower bound on its distance to the footprint, anywhere
//! the robot can be within the horizon and wherever the obstacle's motion can take it, exceeds
//! the planner's reach by [`MEASURED_BEYOND_M`]: it is then neither predicted nor verified
//! against, and the plan's clearance counts it through that bound (a true lower bound, so a
//! clearance is never overstated). Everything nearer is measured exactly, as before.

use std::collections::HashSet;

use super::Snapshot;
use crate::model::geometry::Vec2;
use crate::model::motion::{motion_of, ObstacleMotion};

/// How far beyond the planner's reach obstacles are still predicted and measured exactly,
/// metres: every obstacle of a factory hall's worth of map around the robot (each built-in
/// scene fits inside it, so their plans and clearances are exact as they always were).
pub(crate) const MEASURED_BEYOND_M: f64 = 30.0;

/// The obstacles of a snapshot that can matter.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct InReach {
    /// Snapshot indices of the obstacles not out of reach, in snapshot order.
    pub(crate) indices: Vec<usize>,
    /// For each of `indices`: whether it repeats an earlier one exactly (same vertices, same
    /// motion; a perception stack that reports one object twice, or a client sending 64 copies).
    /// A repeat is verified against like any obstacle, but planned once.
    pub(crate) repeats: Vec<bool>,
    /// A lower bound on the clearance to every obstacle out of reach, over the whole horizon
    /// (infinite when there is none).
    pub(crate) far_clearance: f64,
}

/// The obstacles of `snap` within `reach` (metres, the planner's) plus [`MEASURED_BEYOND_M`].
pub(crate) fn in_reach(snap: &Snapshot<'_>, reach: f64) -> InReach {
    let m = snap.mission;
    let st = &m.settings;
    let robot = &m.robot;
    let here = Vec2::new(snap.state.pose[0], snap.state.pose[1]);
    let look_ahead = (snap.state.time_s - snap.obstacles_time_s).abs() + st.horizon as f64 * st.step_s;
    let travel = robot.limits.max[0].abs().max(robot.limits.min[0].abs()) * st.horizon as f64 * st.step_s;
    let body = robot.radius() + travel;
    let mut found = InReach { indices: Vec::new(), repeats: Vec::new(), far_clearance: f64::INFINITY };
    let mut seen = HashSet::new();
    for (i, o) in snap.obstacles.iter().enumerate() {
        let motion = motion_of(snap.motions, i);
        let centre = o.centroid();
        let drift = (motion.velocity.norm() + motion.growth) * look_ahead;
        let bound = (centre - here).norm() - o.radius_about(centre) - body - drift;
        // A NaN bound (numbers beyond f64) is kept: the exact queries decide conservatively.
        if bound > reach + MEASURED_BEYOND_M {
            found.far_clearance = found.far_clearance.min(bound);
            continue;
        }
        found.indices.push(i);
        found.repeats.push(!seen.insert(key(o.vertices(), motion)));
    }
    found
}

/// The exact bits of a shape and its motion: equal keys, identical obstacles.
fn key(vertices: &[Vec2], motion: ObstacleMotion) -> Vec<u64> {
    let numbers = vertices.iter().flat_map(|v| [v.x, v.y]);
    let motion = [motion.velocity.x, motion.velocity.y, motion.yaw_rate, motion.growth];
    numbers.chain(motion).map(f64::to_bits).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::ConvexPolygon2;
    use crate::scenario::Scenario;

    fn square(x: f64, y: f64) -> ConvexPolygon2 {
        ConvexPolygon2::new(&[
            Vec2::new(x - 0.5, y - 0.5),
            Vec2::new(x + 0.5, y - 0.5),
            Vec2::new(x + 0.5, y + 0.5),
            Vec2::new(x - 0.5, y + 0.5),
        ])
        .unwrap()
    }

    #[test]
    fn far_obstacles_are_left_out_with_a_lower_bound_and_repeats_are_marked() {
        let sc = Scenario::load("factory").unwrap();
        let ledger = sc.mission.empty_ledger();
        let mut obstacles = sc.obstacles.clone();
        let near = obstacles.len();
        obstacles.push(obstacles[0].clone());
        obstacles.push(square(1000.0, 5.0));
        let snap = Snapshot::new(sc.start_state(), &obstacles, &sc.mission, &ledger);
        let found = in_reach(&snap, 5.0);
        assert_eq!(found.indices, (0..=near).collect::<Vec<_>>(), "the far square is out of reach");
        assert_eq!(found.repeats.iter().filter(|r| **r).count(), 1);
        assert!(found.repeats[near], "the copy of obstacle 0");
        // The true clearance to the far square is about 998.5 m less the robot's half-length.
        assert!(found.far_clearance > 35.0 && found.far_clearance < 998.5, "{}", found.far_clearance);
    }

    #[test]
    fn a_far_mover_fast_enough_to_arrive_is_kept() {
        let sc = Scenario::load("factory").unwrap();
        let ledger = sc.mission.empty_ledger();
        let obstacles = vec![square(100.0, 5.0)];
        let coming = [ObstacleMotion { velocity: Vec2::new(-25.0, 0.0), ..ObstacleMotion::STATIC }];
        let snap = Snapshot::new(sc.start_state(), &obstacles, &sc.mission, &ledger);
        assert!(in_reach(&snap, 5.0).indices.is_empty(), "standing 99 m away");
        let snap = Snapshot { motions: &coming, ..snap };
        assert_eq!(in_reach(&snap, 5.0).indices, [0], "25 m/s for 4 s");
    }
}
