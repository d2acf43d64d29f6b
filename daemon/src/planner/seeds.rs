//! The seeds MM may start from, and the choice among them: a pure-pursuit rollout of the guide
//! path (always), and, when the previous plan still covers the present, that plan shifted by the
//! elapsed steps with its tail continued along the guide (`warm`) or braking (`warm-brake`). The
//! seed with the lowest true merit wins; on a tie the earlier one.
//!
//! Moving obstacles. The guide is a path in space and goes around the obstacles that stand
//! still only: a mover has no shape in space that is right for a path. Its shape now would
//! send the guide around where it is, which for a crossing mover is in front of it (racing it
//! to the crossing); its swept area would wall off an aisle it only crosses for a second. The
//! timing is the seeds' and MM's business instead, both of which see every mover at each
//! step's predicted time: when a mover is within reach, two more seeds go in, the guide
//! followed at half the nominal speed (`guide-slow`) and braking from the applied control
//! (`brake`: waiting). Every seed is scored by its true merit against the predicted movers, so
//! a guide rollout that would meet a mover loses to waiting, and MM, started from waiting,
//! moves on behind the mover once the rows of later steps allow (passing behind is reachable
//! because the guide's path through the crossing stays the reference of the follower). On a
//! scene without movers nothing changes.

use super::context::Context;
use super::guide::{fingerprint, follow, Follower, Guide};
use super::reference::Polyline;
use super::verify::braking_controls;
use super::WarmStart;
use crate::model::geometry::Vec2;
use crate::model::kinematics::{position, Control};
use crate::problem::Iterate;

/// The seed MM starts from, and every seed considered.
pub(crate) struct Choice {
    /// Which seed won.
    pub(crate) name: &'static str,
    /// Its controls.
    pub(crate) controls: Vec<Control>,
    /// Every seed considered, in order, with its true merit.
    pub(crate) merits: Vec<(String, f64)>,
}

/// Builds the seeds and picks the one with the lowest true merit. Keeps the guide graph in
/// `warm` (rebuilt when the obstacles within reach or the inflation change).
pub(crate) fn choose(ctx: &Context<'_>, warm: &mut WarmStart) -> Choice {
    let guide_path = guide_path(ctx, warm);
    let follower = follower(ctx);
    let snap = ctx.snap;
    let guide = follow(&follower, &guide_path, snap.state.pose, snap.state.control, ctx.horizon());
    let others = match &warm.previous {
        Some((t_prev, prev)) => warm_seeds(ctx, &follower, &guide_path, *t_prev, prev),
        None => Vec::new(),
    };
    let mut others = others;
    if ctx.obstacles.iter().any(|t| t.moves()) {
        others.extend(yielding_seeds(ctx, &follower, &guide_path));
    }
    pick(ctx, ("guide", guide), others)
}

/// The seeds that yield to movers: the guide followed at half the nominal speed, and braking.
fn yielding_seeds(ctx: &Context<'_>, follower: &Follower, guide_path: &Polyline) -> Vec<(&'static str, Vec<Control>)> {
    let snap = ctx.snap;
    let slow = Follower { nominal_speed: 0.5 * follower.nominal_speed, ..*follower };
    let slow_controls = follow(&slow, guide_path, snap.state.pose, snap.state.control, ctx.horizon());
    let brake = braking_controls(&snap.mission.robot, snap.state.control, ctx.horizon(), ctx.dt());
    vec![("guide-slow", slow_controls), ("brake", brake)]
}

/// The path follower of the seeds, with the robot's limits.
fn follower(ctx: &Context<'_>) -> Follower {
    let robot = &ctx.snap.mission.robot;
    Follower { kinematics: robot.kinematics, limits: robot.limits, nominal_speed: robot.nominal_speed, dt: ctx.dt() }
}

/// The collision-free path the guide seed follows: from the robot through the reference's
/// waypoints ahead of the window's progress (the goal when none is), each leg routed around the
/// guide obstacles.
///
/// The guide only seeds the horizon: it is built from the obstacles within reach, and legs that
/// start beyond reach are drawn straight (this bounds the work per replan whatever the map or
/// the reference holds).
fn guide_path(ctx: &Context<'_>, warm: &mut WarmStart) -> Polyline {
    let m = ctx.snap.mission;
    let inflation = ctx.collision.guide_inflation(&m.robot, &m.settings);
    let guide_obstacles = ctx.collision.guide_obstacles(&ctx.obstacles);
    let fp = fingerprint(&guide_obstacles, inflation);
    if warm.guide.as_ref().is_some_and(|g| g.fingerprint() != fp) {
        warm.guide = None;
    }
    let guide = warm.guide.get_or_insert_with(|| Guide::build(&guide_obstacles, inflation));
    let here = position(&ctx.snap.state.pose);
    let mut guide_points = vec![here];
    for leg in waypoints(ctx).windows(2) {
        if (leg[0] - here).norm() <= ctx.reach {
            guide_points.extend(guide.path(leg[0], leg[1]).into_iter().skip(1));
        } else {
            guide_points.push(leg[1]);
        }
    }
    Polyline::new(&guide_points)
}

/// The robot's position, then the reference's points that end a segment beyond the window's
/// progress; the goal when there are none.
fn waypoints(ctx: &Context<'_>) -> Vec<Vec2> {
    let m = ctx.snap.mission;
    let mut waypoints = vec![position(&ctx.snap.state.pose)];
    let mut acc = 0.0;
    for w in m.reference.windows(2) {
        acc += (w[1] - w[0]).norm();
        if acc > ctx.window.progress + 1e-6 {
            waypoints.push(w[1]);
        }
    }
    if waypoints.len() == 1 {
        waypoints.push(m.goal());
    }
    waypoints
}

/// The previous plan (made at `t_prev`) shifted by the elapsed steps, its tail continued along
/// the guide (`warm`) and braking (`warm-brake`: often the safe choice when what lies beyond the
/// previous horizon is blocked); none when the shift leaves nothing of it.
fn warm_seeds(
    ctx: &Context<'_>,
    follower: &Follower,
    guide_path: &Polyline,
    t_prev: f64,
    prev: &[Control],
) -> Vec<(&'static str, Vec<Control>)> {
    let snap = ctx.snap;
    let (robot, dt) = (&snap.mission.robot, ctx.dt());
    let shift = ((snap.state.time_s - t_prev) / dt).round().max(0.0) as usize;
    let Some(kept) = prev.get(shift..).filter(|kept| !kept.is_empty()) else {
        return Vec::new();
    };
    let mut c: Vec<Control> = kept.to_vec();
    ctx.project(&mut c);
    let states = robot.kinematics.rollout(snap.state.pose, &c, dt);
    let (Some(&end), Some(&last)) = (states.last(), c.last()) else {
        return Vec::new();
    };
    let missing = ctx.horizon() - c.len();
    let mut braking = c.clone();
    braking.extend(braking_controls(robot, last, missing, dt));
    c.extend(follow(follower, guide_path, end, last, missing));
    vec![("warm", c), ("warm-brake", braking)]
}

/// Scores every seed, `first` and then `others`, by its true merit (at the stage of the robot
/// standing still with the initial trust region) and keeps the first with the lowest.
fn pick(ctx: &Context<'_>, first: (&'static str, Vec<Control>), others: Vec<(&'static str, Vec<Control>)>) -> Choice {
    let s0 = ctx.snap.state.pose;
    let horizon = ctx.horizon();
    let standing = Iterate { states: vec![s0; horizon + 1], controls: vec![[0.0; 2]; horizon] };
    let probe = ctx.stage(&standing, ctx.settings().initial_trust());
    let score = |(name, controls): (&'static str, Vec<Control>)| {
        let merit = ctx.evaluate(&probe, &controls).2;
        (name, controls, merit)
    };
    let mut best = score(first);
    let mut merits = vec![(best.0.to_string(), best.2)];
    for seed in others {
        let candidate = score(seed);
        merits.push((candidate.0.to_string(), candidate.2));
        if candidate.2.total_cmp(&best.2).is_lt() {
            best = candidate;
        }
    }
    let (name, controls, _) = best;
    Choice { name, controls, merits }
}
