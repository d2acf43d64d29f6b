//! The plan published when MM's plan does not verify: braking, verified against the movers like
//! any plan; and, when braking is predicted to be struck by a moving obstacle, the escape that
//! keeps the most clearance.
//!
//! Braking used to be the only fallback, and among movers it is not safe: a robot that brakes
//! inside a crossing stands in the mover's path until it arrives (issue 28: every contact of an
//! outside campaign on random traffic). So braking is checked like every plan, at the steps and
//! between them, against every obstacle as predicted. It is published as before (`Unsafe` or
//! `Infeasible`) when it verifies, and when what it fails against stands still (braking short of
//! a static obstacle is the most the robot can do about it, and no rollout is better informed).
//!
//! When a moving obstacle's prediction reaches the braking plan at a step, escapes are rolled
//! out: every target control of a grid (the top speed and half of it forward, reverse where the
//! box allows, and stopping while turning; each straight and turning either way at half and full
//! rate: a stopped robot that turns in place swings its corners out of a sweep), approached at
//! the rate limits and held over the horizon, or held for half of it and then braking; a swerve
//! at the top speed for three steps followed by any other target; and MM's own last plan. Each is
//! verified like any plan and scored: one that verifies beats one that does not, then one that
//! touches nothing standing still beats one that does (a contact with a static obstacle is
//! certain, one with a mover's prediction and its uncertainty margin is not: with a poorly known
//! mover every candidate may fail against it, and the largest clearance alone then chose a plan
//! through a wall), then the larger smallest clearance over the horizon's steps wins, a tie
//! going to the earlier candidate (braking first). A plan that drives into a predicted contact is thus never chosen over one
//! that keeps clear. The winner is published as [`PlanStatus::Escape`], its reason naming the
//! mover, where braking would bring it, the escape taken and what it keeps, or that no candidate
//! is safe. A braking plan that keeps `d_min` to the movers at every step and fails only between
//! two steps is published as braking: such a dip is millimetres (`between_steps`).

use super::context::Context;
use super::recovery::CONTACT_TOLERANCE;
use super::verify::{braking_controls, clearance_now, required_clearance, verify, Verification};
use super::{Plan, PlanStatus};
use crate::model::kinematics::{Control, State};

/// A candidate: its name, controls and exact rollout, how it verified, and whether it keeps
/// clear of every obstacle that stands still.
struct Candidate {
    name: String,
    controls: Vec<Control>,
    states: Vec<State>,
    verification: Verification,
    clear_of_still: bool,
}

impl Candidate {
    /// Passed first; then clear of what stands still (a contact there is certain, one with a
    /// mover's prediction and its margin is not); then the smallest clearance (NaN last).
    fn score(&self) -> (bool, bool, f64) {
        let c = self.verification.min_clearance();
        (self.verification.passed(), self.clear_of_still, if c.is_nan() { f64::NEG_INFINITY } else { c })
    }

    fn beats(&self, other: &Candidate) -> bool {
        let (a, b) = (self.score(), other.score());
        (a.0, a.1) > (b.0, b.1) || ((a.0, a.1) == (b.0, b.1) && a.2 > b.2)
    }
}

/// The status and plan to publish instead of an MM plan that failed as `status` (`Unsafe` or
/// `Infeasible`); `optimised` is MM's last iterate's controls, when MM produced one.
pub(crate) fn fallback(ctx: &Context<'_>, status: PlanStatus, optimised: Option<&[Control]>) -> (PlanStatus, Plan) {
    let snap = ctx.snap;
    let m = snap.mission;
    let (horizon, dt) = (ctx.horizon(), ctx.dt());
    let threshold = required_clearance(m.settings.d_min, clearance_now(&m.robot, snap.state.pose, &ctx.all));
    let moving = |i: usize| ctx.all.get(i).is_some_and(|t| t.moves());
    let candidate = |name: String, controls: Vec<Control>| {
        let states = m.robot.kinematics.rollout(snap.state.pose, &controls, dt);
        let verification = verify(&m.robot, &states, &controls, dt, &ctx.all, threshold);
        let clear_of_still = verification.closest(|i| !moving(i)).is_none_or(|(_, _, c)| c > CONTACT_TOLERANCE);
        Candidate { name, controls, states, verification, clear_of_still }
    };
    let brake = candidate("braking".into(), braking_controls(&m.robot, snap.state.control, horizon, dt));
    let threat = brake.verification.closest(moving).filter(|(_, _, c)| *c < threshold);
    let Some((track, step, reached)) = threat.filter(|_| !brake.verification.passed()) else {
        return (status, plan_of(ctx, brake));
    };
    let mut best = brake;
    let escapes = escape_controls(ctx).into_iter().map(|(name, c)| candidate(name, c));
    let mm = optimised.map(|c| candidate("the optimised plan".into(), c.to_vec()));
    for c in escapes.chain(mm) {
        if c.beats(&best) {
            best = c;
        }
    }
    let obstacle = ctx.all_index.get(track).copied().unwrap_or(track);
    let threat = format!(
        "braking is predicted to come within {reached:.2} m of moving obstacle {obstacle} in {:.1} s",
        step as f64 * dt
    );
    let kept = best.verification.min_clearance();
    let reason = if best.verification.passed() {
        format!("{threat}; escape: {}, keeping {kept:.2} m", best.name)
    } else {
        format!("{threat}; no candidate is safe: {} keeps the most, {kept:.2} m", best.name)
    };
    (PlanStatus::Escape(reason), plan_of(ctx, best))
}

/// Steps the first part of a two-part escape is held.
const FIRST_PART_STEPS: usize = 3;

/// The escapes' controls (see the module documentation), named.
fn escape_controls(ctx: &Context<'_>) -> Vec<(String, Vec<Control>)> {
    let robot = &ctx.snap.mission.robot;
    let lim = &robot.limits;
    let (horizon, dt) = (ctx.horizon(), ctx.dt());
    let stop = lim.min[0].max(0.0);
    let mut speeds = vec![("full", lim.max[0]), ("half", 0.5 * lim.max[0]), ("stop", stop)];
    if lim.min[0] < 0.0 {
        speeds.push(("reverse", lim.min[0]));
    }
    let centre = 0.0f64.clamp(lim.min[1], lim.max[1]);
    let turns = [
        ("straight", centre),
        ("left", 0.5 * lim.max[1]),
        ("hard-left", lim.max[1]),
        ("right", 0.5 * lim.min[1]),
        ("hard-right", lim.min[1]),
    ];
    // Stopping straight is braking, the first candidate.
    let targets: Vec<(String, Control)> = speeds
        .iter()
        .flat_map(|(sn, v)| turns.iter().map(move |(tn, w)| (format!("{sn} {tn}"), [*v, *w])))
        .filter(|(_, t)| t[0] != stop || t[1] != centre)
        .collect();
    let u0 = ctx.snap.state.control;
    let rollout = |parts: &[(Control, usize)]| {
        let mut u = u0;
        let mut out = Vec::with_capacity(horizon);
        for &(target, steps) in parts {
            for _ in 0..steps.min(horizon - out.len()) {
                u = lim.step_towards(u, target, dt);
                out.push(u);
            }
        }
        out
    };
    let mut out = Vec::new();
    for (name, t) in &targets {
        out.push((name.clone(), rollout(&[(*t, horizon)])));
        let mut then_brake = rollout(&[(*t, horizon / 2)]);
        let last = then_brake.last().copied().unwrap_or(u0);
        then_brake.extend(braking_controls(robot, last, horizon - then_brake.len(), dt));
        out.push((format!("{name}, then braking"), then_brake));
    }
    // Two parts: turning away at the top speed for a few steps, then any other target (swerve
    // and straighten, swerve and back off).
    for (first, a) in targets.iter().filter(|(_, t)| t[0] == lim.max[0] && t[1] != centre) {
        for (second, b) in targets.iter().filter(|(n, _)| n.as_str() != first.as_str()) {
            out.push((format!("{first}, then {second}"), rollout(&[(*a, FIRST_PART_STEPS), (*b, horizon)])));
        }
    }
    out
}

/// The published plan of a candidate: its rollout, clearances (the far obstacles' bound is
/// applied by the caller) and rates.
fn plan_of(ctx: &Context<'_>, c: Candidate) -> Plan {
    let m = ctx.snap.mission;
    let rates = m.rates_along(&c.states);
    Plan { states: c.states, controls: c.controls, clearance: c.verification.clearance, rates }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::{ConvexPolygon2, Vec2};
    use crate::model::motion::ObstacleMotion;
    use crate::planner::context::term_table;
    use crate::planner::{RobotState, Snapshot};
    use crate::scenario::Scenario;

    /// The fallback of a robot at (5, 5) heading +x at `v`, among `obstacles` moving as `motions`.
    fn fallback_among(v: f64, obstacles: &[ConvexPolygon2], motions: &[ObstacleMotion]) -> (PlanStatus, Plan, f64) {
        let sc = Scenario::load("factory-traffic").expect("built in");
        let ledger = sc.mission.empty_ledger();
        let state = RobotState { pose: [5.0, 5.0, 0.0], control: [v, 0.0], time_s: 0.0 };
        let snap = Snapshot::new(state, obstacles, &sc.mission, &ledger).with_motions(motions, 0.0);
        let ctx = Context::new(&snap, 0.0, term_table(&sc.mission));
        let (status, plan) = fallback(&ctx, PlanStatus::Unsafe, None);
        (status, plan, sc.mission.settings.d_min)
    }

    fn square(c: Vec2, half: f64) -> ConvexPolygon2 {
        ConvexPolygon2::rectangle(c, Vec2::new(half, half), 0.0).expect("a square")
    }

    fn moving(vx: f64, vy: f64) -> ObstacleMotion {
        ObstacleMotion { velocity: Vec2::new(vx, vy), yaw_rate: 0.0, growth: 0.0 }
    }

    /// A person crossing 0.6 m ahead at 1.2 m/s: braking from 0.8 m/s stops the robot in the
    /// crossing and is struck; driving on at full speed clears it, and is what is published.
    #[test]
    fn braking_in_a_crossing_gives_way_to_driving_on() {
        let person = [square(Vec2::new(5.75, 7.6), 0.3)];
        let (status, plan, d_min) = fallback_among(0.8, &person, &[moving(0.0, -1.2)]);
        let PlanStatus::Escape(reason) = &status else { panic!("{status:?}") };
        assert!(reason.starts_with("braking is predicted to come within"), "{reason}");
        assert!(reason.contains("moving obstacle 0") && reason.contains("; escape: full"), "{reason}");
        assert!(plan.clearance.iter().all(|c| *c >= d_min), "{:?}", plan.clearance);
        assert!(plan.controls[0][0] > 0.8, "it accelerates: {:?}", plan.controls[0]);
    }

    /// The same person far off to the side, and a static box ahead: braking keeps clear of the
    /// mover, so it is published as before, with the status it was given.
    #[test]
    fn braking_clear_of_every_mover_stays_braking() {
        let obstacles = [square(Vec2::new(5.75, 20.0), 0.3), square(Vec2::new(5.9, 5.0), 0.2)];
        let (status, plan, _) = fallback_among(0.8, &obstacles, &[moving(0.0, -1.2), ObstacleMotion::STATIC]);
        assert_eq!(status, PlanStatus::Unsafe);
        assert!(plan.controls.iter().all(|u| u[0] <= 0.8), "braking: {:?}", plan.controls);
        assert_eq!(plan.controls.last().map(|u| u[0]), Some(0.0));
    }

    /// A wall 8 m wide at 3 m/s from 1 m behind: nothing escapes it, and the reason says so.
    #[test]
    fn no_safe_candidate_is_said_and_the_best_is_published() {
        let wall = [ConvexPolygon2::rectangle(Vec2::new(3.7, 5.0), Vec2::new(0.25, 4.0), 0.0).expect("a box")];
        let (status, plan, _) = fallback_among(0.0, &wall, &[moving(3.0, 0.0)]);
        let PlanStatus::Escape(reason) = &status else { panic!("{status:?}") };
        assert!(reason.contains("no candidate is safe"), "{reason}");
        assert!(plan.controls[0][0] > 0.0, "running ahead of it keeps the most: {reason}");
    }
}
