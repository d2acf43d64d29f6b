//! The collision model's decisions, in one place: the safety distances it requires, the guide's
//! inflation and obstacles, which (obstacle, step) pairs the program keeps at an iterate and
//! their normals, the clearance it guards, and the collision term the scheme stamps.

use super::mission::Robot;
use super::scheme::CollisionModel;
use super::settings::PlannerSettings;
use crate::model::geometry::{separation, ConvexPolygon2, Pose2, Vec2};
use crate::model::kinematics::{angle_diff, position, State};
use crate::model::motion::ObstacleTrack;
use crate::problem::terms::{CollisionDual, PointMass};
use crate::problem::{CollisionPair, SafetySpec, Term};

/// Clearance added to the required distance inside the program, so that the exact rollout of a
/// plan whose rows are active still verifies (the rollout differs from the linearized model to
/// second order: about 1 cm at a 0.3 m trust region, see `kinematics` tests).
const VERIFY_MARGIN: f64 = 0.01;
/// Penalty per metre per step inside the margin band (`SafetySpec::band_penalty`): enough to keep
/// plans out of the band when the gain is small, far below the slack penalty below `required`.
const BAND_PENALTY: f64 = 10.0;

/// The footprint's extent across its heading (robot frame `y`), metres.
pub(crate) fn robot_width(robot: &Robot) -> f64 {
    let ys = robot.footprint.vertices().iter().map(|v| v.y);
    let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| (lo.min(y), hi.max(y)));
    (hi - lo).max(0.0)
}

impl CollisionModel {
    /// The clearance required and the largest safety distance: PMM's disc margin (both),
    /// OBCA's fixed distance (both, at least `d_min`), or `[d_min, max(d_max, d_min)]`.
    fn safety_distances(self, st: &PlannerSettings) -> (f64, f64) {
        match self {
            CollisionModel::PointMass => (st.pmm_margin, st.pmm_margin),
            CollisionModel::DualFixed => (st.fixed_distance.max(st.d_min), st.fixed_distance.max(st.d_min)),
            CollisionModel::DualTimeVarying => (st.d_min, st.d_max.max(st.d_min)),
        }
    }

    /// The safety spec of the program and the merit.
    pub(crate) fn safety_spec(self, st: &PlannerSettings) -> SafetySpec {
        let (required, d_max) = self.safety_distances(st);
        SafetySpec {
            required,
            d_max,
            margin: VERIFY_MARGIN,
            band_penalty: BAND_PENALTY,
            slack_penalty: st.slack_penalty,
        }
    }

    /// How far the guide keeps from the obstacles: the robot's radius plus PMM's margin for the
    /// disc model, the footprint's smallest offset plus `d_min` for the exact shapes, and never
    /// less than half the robot's width plus `d_min`; plus the guide margin.
    ///
    /// The floor is the gap rule: two obstacles closer than the robot's width plus `2 d_min`
    /// overlap once inflated by it (the inflation is mitred, so it contains the disc's Minkowski
    /// sum), and the guide never routes between them. The smallest offset alone breaks the rule
    /// for a footprint whose origin lies near an edge (a car's rear bumper).
    pub(crate) fn guide_inflation(self, robot: &Robot, st: &PlannerSettings) -> f64 {
        let clearance = match self {
            CollisionModel::PointMass => robot.radius() + st.pmm_margin,
            CollisionModel::DualFixed | CollisionModel::DualTimeVarying => {
                robot.footprint.offsets().iter().copied().fold(f64::INFINITY, f64::min) + st.d_min
            }
        };
        clearance.max(0.5 * robot_width(robot) + st.d_min) + st.guide_margin
    }

    /// The obstacles the guide goes around: each obstacle's disc (as a circumscribing 16-gon)
    /// for the disc model, the obstacles themselves for the exact shapes. Only the obstacles
    /// that do not move: the guide is a path in space, and no shape of a mover in space is right
    /// for it (see `seeds`, where the timing is chosen).
    pub(crate) fn guide_obstacles(self, obstacles: &[ObstacleTrack]) -> Vec<ConvexPolygon2> {
        let still = obstacles.iter().filter(|t| !t.moves()).map(|t| t.at(0));
        match self {
            CollisionModel::PointMass => still.map(disc_polygon).collect(),
            CollisionModel::DualFixed | CollisionModel::DualTimeVarying => still.cloned().collect(),
        }
    }

    /// The (obstacle, step) pairs kept at the iterate `states` (`s_0..s_H`), obstacle by obstacle
    /// and step by step: those whose guarded clearance is within `safety.d_max + margin + reach`
    /// (the disc model: within `required + margin + reach`), with the normal from the obstacle
    /// towards the robot (the disc model: from the centroid; exact shapes: parry's). Each step
    /// meets the obstacle predicted to that step, its planning margin added to the threshold.
    ///
    /// With `between` (the step length, seconds) an exact-shape pair also gets the interval
    /// before its step stamped ([`CollisionPair::between`]) where that interval may dip within
    /// `required + margin + reach` at the iterate ([`may_dip`]).
    pub(crate) fn pairs(
        self,
        robot: &Robot,
        obstacles: &[ObstacleTrack],
        states: &[State],
        safety: &SafetySpec,
        (reach, between): (f64, Option<f64>),
        cap: usize,
    ) -> (Vec<CollisionPair>, usize) {
        let mut pairs = Vec::new();
        for (i, track) in obstacles.iter().enumerate() {
            match self {
                CollisionModel::PointMass => point_mass_pairs(robot, track, i, states, safety, reach, &mut pairs),
                CollisionModel::DualFixed | CollisionModel::DualTimeVarying => {
                    dual_pairs(robot, track, i, states, safety, (reach, between), &mut pairs);
                }
            }
        }
        keep_nearest(pairs, cap)
    }

    /// The clearance the model guards at steps `1..=H` of `states`: for the exact shapes the
    /// exact `clearance` (the clearance to the predicted obstacles less their uncertainty
    /// margin), less the between-step allowance of movers where there are any; for the disc
    /// model the smallest gap between the robot's disc and the obstacles' discs at their
    /// predicted centres, less their planning margin.
    pub(crate) fn guarded(
        self,
        robot: &Robot,
        states: &[State],
        obstacles: &[ObstacleTrack],
        clearance: &[f64],
    ) -> Vec<f64> {
        let nearest = |gap: &dyn Fn(&ObstacleTrack) -> f64| obstacles.iter().map(gap).fold(f64::INFINITY, f64::min);
        match self {
            CollisionModel::PointMass => {
                let r_max = robot.radius();
                (1..states.len())
                    .map(|h| {
                        nearest(&|t| {
                            let (o, c) = (t.at(h), t.at(h).centroid());
                            (position(&states[h]) - c).norm() - r_max - o.radius_about(c) - t.planning_margin(h)
                        })
                    })
                    .collect()
            }
            CollisionModel::DualFixed | CollisionModel::DualTimeVarying => {
                if !obstacles.iter().any(|t| t.moves()) {
                    return clearance.to_vec();
                }
                (1..states.len())
                    .map(|h| {
                        let s = states[h];
                        nearest(&|t| {
                            separation(&robot.footprint, Pose2::new(s[0], s[1], s[2]), t.at(h)).distance
                                - t.planning_margin(h)
                        })
                    })
                    .collect()
            }
        }
    }

    /// The collision term the scheme stamps: disc rows or dual rows.
    pub(crate) fn term(self) -> Box<dyn Term> {
        match self {
            CollisionModel::PointMass => Box::new(PointMass),
            CollisionModel::DualFixed | CollisionModel::DualTimeVarying => Box::new(CollisionDual),
        }
    }
}

/// The disc model's pairs of obstacle `i` (see [`CollisionModel::pairs`]), each with its gap.
fn point_mass_pairs(
    robot: &Robot,
    track: &ObstacleTrack,
    i: usize,
    states: &[State],
    safety: &SafetySpec,
    reach: f64,
    pairs: &mut Vec<(f64, CollisionPair)>,
) {
    let r_max = robot.radius();
    for (h, s) in states.iter().enumerate().skip(1) {
        let o = track.at(h);
        let c = o.centroid();
        let d = position(s) - c;
        let gap = d.norm() - r_max - o.radius_about(c) - track.planning_margin(h);
        if gap <= safety.required + safety.margin + reach {
            let normal = if d.norm() > 1e-9 { d / d.norm() } else { Vec2::new(1.0, 0.0) };
            pairs.push((gap, CollisionPair { step: h, obstacle: i, normal, between: false }));
        }
    }
}

/// The exact shapes' pairs of obstacle `i` (see [`CollisionModel::pairs`]), each with its
/// clearance less the planning margin.
fn dual_pairs(
    robot: &Robot,
    track: &ObstacleTrack,
    i: usize,
    states: &[State],
    safety: &SafetySpec,
    (reach, between): (f64, Option<f64>),
    pairs: &mut Vec<(f64, CollisionPair)>,
) {
    let clearance = |h: usize| {
        let s = states[h];
        let sep = separation(&robot.footprint, Pose2::new(s[0], s[1], s[2]), track.at(h));
        (sep.distance - track.planning_margin(h), sep.normal)
    };
    // The clearance at the step before, tracked only when the intervals are stamped. A lane
    // turn's corner may lie inside an interval, where the obstacle's extreme is not convex in
    // time (what the interval rows rest on): its intervals are left to the repair.
    let between = between.filter(|_| !track.turns());
    let mut before = between.filter(|_| !states.is_empty()).map(|_| clearance(0).0);
    for h in 1..states.len() {
        let (d, normal) = clearance(h);
        if d <= safety.d_max + safety.margin + reach {
            let dips = match (between, before) {
                (Some(dt), Some(b)) => may_dip(
                    robot,
                    track,
                    (&states[h - 1], &states[h]),
                    (b, d),
                    dt,
                    safety.required + safety.margin + reach,
                ),
                _ => false,
            };
            pairs.push((d, CollisionPair { step: h, obstacle: i, normal, between: dips }));
        }
        before = before.map(|_| d);
    }
}

/// Whether the clearance between two steps of the iterate may fall to `limit`: the Lipschitz
/// bound of `planner::between_steps` at the iterate, `(c_a + c_b - L dt) / 2 <= limit`, with
/// `L dt` what the robot's points moved (`|dp| + r_max |dtheta|`) plus what the obstacle's
/// points and its margin may move in `dt`.
fn may_dip(
    robot: &Robot,
    track: &ObstacleTrack,
    (a, b): (&State, &State),
    (ca, cb): (f64, f64),
    dt: f64,
    limit: f64,
) -> bool {
    let robot_moved = (position(b) - position(a)).norm() + robot.radius() * angle_diff(b[2], a[2]).abs();
    let obstacle_moved = (track.point_speed() + track.motion().growth) * dt;
    0.5 * (ca + cb - robot_moved - obstacle_moved) <= limit
}

/// The pairs with at most `cap` per step, the nearest of each step (by the gap each was kept
/// with), in their original order; and how many were left out.
///
/// Why a cap: the program grows with the pairs (each a second-order cone and its multipliers),
/// and 64 obstacles near the robot made one MM iteration take about 100 ms where a built-in
/// scene takes 5. The pairs left out are the farther ones at their step; verification still
/// checks every obstacle, so a plan that comes too close to one left out fails as any other.
/// Where no step has more than `cap` pairs (every built-in scene at the default), nothing
/// changes.
fn keep_nearest(pairs: Vec<(f64, CollisionPair)>, cap: usize) -> (Vec<CollisionPair>, usize) {
    let mut by_step: std::collections::BTreeMap<usize, Vec<(f64, usize)>> = std::collections::BTreeMap::new();
    for (k, (gap, p)) in pairs.iter().enumerate() {
        by_step.entry(p.step).or_default().push((*gap, k));
    }
    let mut keep = vec![true; pairs.len()];
    for step in by_step.values_mut().filter(|v| v.len() > cap) {
        step.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(_, k) in &step[cap..] {
            keep[k] = false;
        }
    }
    let left_out = keep.iter().filter(|k| !**k).count();
    let kept = pairs.into_iter().zip(keep).filter(|(_, k)| *k).map(|((_, p), _)| p).collect();
    (kept, left_out)
}

/// A 16-gon circumscribing the obstacle's disc about its centroid (the PMM guide's obstacle).
///
/// The 16-gon is convex by construction, however small the obstacle (a triangle of
/// circumradius 0.4 mm made the input-validation check refuse it: issue 13, finding 2). Should
/// it still not be representable (a radius below the rounding of the centre's coordinates),
/// the obstacle itself stands in: at that size it is its own disc to within rounding, and the
/// guide only decides sides.
fn disc_polygon(o: &ConvexPolygon2) -> ConvexPolygon2 {
    let c = o.centroid();
    let r = o.radius_about(c) / (std::f64::consts::PI / 16.0).cos();
    ConvexPolygon2::regular(c, r, 16).unwrap_or_else(|_| o.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(step: usize, obstacle: usize) -> CollisionPair {
        CollisionPair { step, obstacle, normal: Vec2::new(1.0, 0.0), between: false }
    }

    #[test]
    fn the_cap_keeps_the_nearest_pairs_of_each_step_in_their_order() {
        let pairs = vec![
            (0.5, pair(1, 0)),
            (0.1, pair(1, 1)),
            (0.3, pair(1, 2)),
            (0.9, pair(2, 0)),
            (0.2, pair(1, 3)),
            (0.4, pair(2, 1)),
        ];
        let (kept, left_out) = keep_nearest(pairs.clone(), 2);
        let ids: Vec<(usize, usize)> = kept.iter().map(|p| (p.step, p.obstacle)).collect();
        assert_eq!(ids, vec![(1, 1), (2, 0), (1, 3), (2, 1)]);
        assert_eq!(left_out, 2);
        let (all, none) = keep_nearest(pairs.clone(), 8);
        assert_eq!(all.len(), pairs.len());
        assert_eq!(none, 0);
    }
}
