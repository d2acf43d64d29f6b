//! The seeds MM may start from, and the choice among them.
//!
//! Seeds, rebuilt every replan: a pure-pursuit rollout of the guide path (`guide`, always); a
//! rollout of the guide's way round the other side of the first obstacle it bends around
//! (`guide-alt`), when the first is blocked (the guide seed makes no progress, or the robot has
//! stood still for half the stall window); and, when the previous plan still covers the
//! present, that plan shifted by the elapsed steps with its tail continued along the guide
//! (`warm`) or braking (`warm-brake`); and, for a car that can reverse with its goal inside a
//! turning circle, the reverse manoeuvre (`reverse`, `super::reverse`), preferred while it is
//! safe.
//!
//! Detour: once the robot has stood still (gained less than the stall threshold) for half the
//! stall window, the replan tracks the guide's path instead of the reference, and goes on doing
//! so, replan after replan, until the guide's path to the next waypoint is straight again
//! (nothing left between the robot and it). The reference's tracking term is what pulls a plan
//! back towards a reference that runs through an obstacle or a gap the robot cannot pass; the
//! guide's path is collision-free and keeps the robot's width plus `2 d_min` through gaps.
//! Where the robot never stops (the built-in scenes, for every scheme that reaches the goal)
//! no detour starts, and the plans are those of before.
//!
//! The comparison: each seed's *progress* is how much it shortens the guide's collision-free
//! distance to the next waypoint (plus the reference beyond it), from the robot to the seed's
//! last state. A seed that makes no progress (less than [`min_progress`]) is left out when a
//! seed without a safety violation makes progress; among the rest the lowest true merit wins,
//! on a tie the earlier seed. So a shifted previous plan standing still, which costs nothing
//! when the speed term's weight is 0, no longer beats a guide seed that drives round the
//! obstacle; where every seed progresses (or none does), the merit decides as before.
//!
//! Moving obstacles. The guide is a path in space and goes around the obstacles that stand
//! still only: a mover has no shape in space that is right for a path. Its shape now would
//! send the guide around where it is, which for a crossing mover is in front of it (racing it
//! to the crossing); its swept area would wall off an aisle it only crosses for a second. The
//! timing is the seeds' and MM's business instead, both of which see every mover at each
//! step's predicted time: when a mover is within reach, three more seeds go in, the guide
//! followed at half the nominal speed (`guide-slow`), braking from the applied control
//! (`brake`: waiting), and the guide followed to a stop short of the first point where its path
//! meets a mover's predicted sweep (`yield`: waiting outside a crossing, not inside it). Every
//! seed is scored by its true merit against the predicted movers, so a guide rollout that would
//! meet a mover loses to waiting, and MM, started from waiting, moves on behind the mover once
//! the rows of later steps allow (passing behind is reachable because the guide's path through
//! the crossing stays the reference of the follower). On a
//! scene without movers nothing changes.

use super::context::Context;
use super::guide::{fingerprint, follow, Follower, Guide};
use super::progress::{stall_threshold_m, ProgressSample};
use super::reference::Polyline;
use super::verify::braking_controls;
use super::{SeedKind, WarmStart};
use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::model::kinematics::{position, Control};
use crate::problem::Iterate;

/// The seed MM starts from, and every seed considered.
pub(crate) struct Choice {
    /// Which seed won.
    pub(crate) name: SeedKind,
    /// Its controls.
    pub(crate) controls: Vec<Control>,
    /// Every seed considered, in order, with its true merit.
    pub(crate) merits: Vec<(SeedKind, f64)>,
    /// Whether the guide found a route for every leg it routes.
    pub(crate) routed: bool,
    /// Whether the replan tracks the guide's path (a detour) instead of the reference.
    pub(crate) detour: bool,
    /// The guide's collision-free distance to go from the robot, metres (`None`: no guide).
    pub(crate) route_to_go_m: Option<f64>,
}

/// The guide's path for this replan, its alternative, and how far the guide measures from a
/// point to where the seeds head.
struct Route {
    path: Polyline,
    alternative: Option<Polyline>,
    routed: bool,
    /// Whether the first leg bends round an obstacle.
    bends: bool,
    /// The first waypoint ahead, and the reference's length beyond it.
    target: (Vec2, f64),
}

/// Builds the seeds and picks one (see the module documentation). Keeps the guide graph in
/// `warm` (rebuilt when the obstacles within reach or the inflation change).
pub(crate) fn choose(ctx: &mut Context<'_>, warm: &mut WarmStart) -> Choice {
    let mut route = guide_route(ctx, warm);
    let here = position(&ctx.snap.state.pose);
    // The guide's distance to go from the robot, computed once: the seeds' progress, the
    // progress threshold and the monitor all measure from it.
    let mut to_go_here = warm.guide.as_ref().map_or(f64::INFINITY, |g| distance_to_go(g, here, route.target));
    let now = ProgressSample::of(ctx.snap, ctx.window.progress, Some(to_go_here).filter(|d| d.is_finite()));
    let (window, threshold) = (ctx.snap.mission.settings.stall_window_s, stall_threshold_m(ctx.snap.mission));
    let stood_still = warm.monitor.still_for(&now, threshold) >= 0.5 * window;
    // At the last replan before the monitor would call it a stall (its judgement over the window
    // less one step), another route is tried.
    if warm.monitor.gained_over(&now, window - ctx.dt()).is_some_and(|gain| gain < threshold) {
        if let Some(rerouted) = close_failed_passage(ctx, warm, &route.path) {
            route = rerouted;
            let before = to_go_here;
            to_go_here = warm.guide.as_ref().map_or(f64::INFINITY, |g| distance_to_go(g, here, route.target));
            // The monitor measures the samples it holds by the new route from here on.
            warm.monitor.rebase_route(to_go_here - before);
        }
    }
    let route_to_go_m = Some(to_go_here).filter(|d| d.is_finite());
    warm.detour = (warm.detour || stood_still) && route.bends;
    if warm.detour {
        ctx.detour(&route.path);
    }
    let ctx = &*ctx;
    let follower = follower(ctx);
    let snap = ctx.snap;
    let (s0, u0, horizon) = (snap.state.pose, snap.state.control, ctx.horizon());
    let mut seeds = vec![(SeedKind::Guide, follow(&follower, &route.path, s0, u0, horizon))];
    let guide = warm.guide.as_ref();
    let to_go = |p: Vec2| guide.map_or(f64::INFINITY, |g| distance_to_go(g, p, route.target));
    let progress_of = |controls: &[Control]| {
        let states = snap.mission.robot.kinematics.rollout(s0, controls, ctx.dt());
        let end = states.last().map_or(position(&s0), position);
        to_go_here - to_go(end)
    };
    let needed = min_progress(ctx, to_go_here);
    if let Some(alt) = &route.alternative {
        if progress_of(&seeds[0].1) < needed || stood_still {
            seeds.push((SeedKind::GuideAlt, follow(&follower, alt, s0, u0, horizon)));
        }
    }
    if let Some((t_prev, prev)) = &warm.previous {
        seeds.extend(warm_seeds(ctx, &follower, &route.path, *t_prev, prev));
    }
    if ctx.obstacles.iter().any(|t| t.moves()) {
        seeds.extend(yielding_seeds(ctx, &follower, &route.path));
    }
    let forced = super::reverse::manoeuvre(ctx, &follower).map(|c| {
        seeds.push((SeedKind::Reverse, c));
        seeds.len() - 1
    });
    let progress: Vec<f64> = seeds.iter().map(|(_, c)| progress_of(c)).collect();
    let mut choice = pick(ctx, seeds, &progress, needed, forced);
    choice.routed = route.routed;
    choice.detour = warm.detour;
    choice.route_to_go_m = route_to_go_m;
    choice
}

/// Closes the narrowest passage of the guide's `path` ahead of a robot that has stood still
/// with no mover near (`super::blocked_passages`), and returns the route with it closed; `None`
/// (nothing closed) when a mover is near, the mission's passages are used up, the last one was
/// closed less than a stall window ago, or the guide finds no route with it closed.
fn close_failed_passage(ctx: &Context<'_>, warm: &mut WarmStart, path: &Polyline) -> Option<Route> {
    use super::blocked_passages::{narrowest_ahead, MAX_BLOCKED_PASSAGES};
    let snap = ctx.snap;
    let now = snap.state.time_s;
    let window = snap.mission.settings.stall_window_s;
    let recent = warm.blocked.last().is_some_and(|b| now - b.since_s < window);
    if warm.blocked.len() >= MAX_BLOCKED_PASSAGES || recent || super::progress::nearby_mover(snap).is_some() {
        return None;
    }
    let here = position(&snap.state.pose);
    let still = ctx.collision.guide_obstacles(&ctx.obstacles);
    let passage = narrowest_ahead(path, path.project(here, 0.0), &still, now)?;
    // A robot standing on the bar is not closed in: the guide would let it through a bar it
    // stands on.
    if passage.covers(here) {
        return None;
    }
    warm.blocked.push(passage);
    let route = guide_route(ctx, warm);
    if !route.routed {
        warm.blocked.pop();
        warm.guide = None;
        return None;
    }
    Some(route)
}

/// The progress below which a seed makes none: a tenth of what the nominal speed covers over
/// the horizon or of the distance left to go beyond the goal tolerance, whichever is less, and
/// at least [`super::progress::MIN_STALL_PROGRESS_M`].
fn min_progress(ctx: &Context<'_>, to_go: f64) -> f64 {
    let m = ctx.snap.mission;
    let drive = m.robot.nominal_speed.abs() * ctx.horizon() as f64 * ctx.dt();
    (0.1 * drive.min(to_go - m.goal_tolerance)).max(super::progress::MIN_STALL_PROGRESS_M)
}

/// The guide's collision-free distance from `p` to the target waypoint, plus the reference
/// beyond it (the straight distance when the guide has no route).
fn distance_to_go(guide: &Guide, p: Vec2, (target, beyond): (Vec2, f64)) -> f64 {
    let path = guide.path(p, target);
    path.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>() + beyond
}

/// The seeds that yield to movers: the guide followed at half the nominal speed, braking, and
/// the guide followed to a stop short of the movers' predicted sweeps ([`yield_seed`]).
fn yielding_seeds(ctx: &Context<'_>, follower: &Follower, guide_path: &Polyline) -> Vec<(SeedKind, Vec<Control>)> {
    let snap = ctx.snap;
    let slow = Follower { nominal_speed: 0.5 * follower.nominal_speed, ..*follower };
    let slow_controls = follow(&slow, guide_path, snap.state.pose, snap.state.control, ctx.horizon());
    let brake = braking_controls(&snap.mission.robot, snap.state.control, ctx.horizon(), ctx.dt());
    let mut seeds = vec![(SeedKind::GuideSlow, slow_controls), (SeedKind::Brake, brake)];
    seeds.extend(yield_seed(ctx, follower, guide_path).map(|c| (SeedKind::Yield, c)));
    seeds
}

/// Spacing of the points at which the guide's path is tested against the movers' sweeps, metres.
const YIELD_SAMPLE_M: f64 = 0.1;

/// The guide followed to a stop short of the first point of its path (within what the nominal
/// speed covers over the horizon) where the footprint, headed along the path, would come within
/// `d_min` of a mover's predicted sweep over the horizon (its uncertainty margin included): the
/// robot waits outside a crossing instead of braking inside it. `None` when the path meets no
/// sweep within that distance, or meets one before the robot has room to stop short of it
/// (braking is then the seed that waits).
fn yield_seed(ctx: &Context<'_>, follower: &Follower, guide_path: &Polyline) -> Option<Vec<Control>> {
    let snap = ctx.snap;
    let m = snap.mission;
    let sweeps: Vec<_> = ctx.obstacles.iter().filter(|t| t.moves()).map(|t| t.swept()).collect();
    if sweeps.is_empty() {
        return None;
    }
    let start = guide_path.project(position(&snap.state.pose), 0.0);
    let reach = m.robot.nominal_speed.abs() * ctx.horizon() as f64 * ctx.dt();
    let first = sweeps
        .iter()
        .filter_map(|(shape, margin)| first_meeting(ctx, guide_path, start, reach, shape, *margin))
        .min_by(f64::total_cmp)?;
    let stop = first - YIELD_SAMPLE_M;
    if stop <= start + YIELD_SAMPLE_M {
        return None;
    }
    let mut points: Vec<Vec2> = vec![position(&snap.state.pose)];
    let samples_to_stop = ((stop - start) / YIELD_SAMPLE_M).round() as usize;
    points.extend((1..=samples_to_stop).map(|k| guide_path.at(start + k as f64 * YIELD_SAMPLE_M).0));
    Some(follow(follower, &Polyline::new(&points), snap.state.pose, snap.state.control, ctx.horizon()))
}

/// The first arc length, after `start` and within `reach`, at which the footprint headed along
/// `path` comes within `d_min + margin` of `shape`.
fn first_meeting(
    ctx: &Context<'_>,
    path: &Polyline,
    start: f64,
    reach: f64,
    shape: &ConvexPolygon2,
    margin: f64,
) -> Option<f64> {
    let m = ctx.snap.mission;
    let samples = (reach / YIELD_SAMPLE_M).ceil() as usize;
    (1..=samples).map(|k| start + k as f64 * YIELD_SAMPLE_M).find(|&s| {
        let (p, heading) = path.at(s);
        let pose = crate::model::geometry::Pose2::new(p.x, p.y, heading);
        crate::model::geometry::distance(&m.robot.footprint, pose, shape) < m.settings.d_min + margin
    })
}

/// The path follower of the seeds, with the robot's limits.
fn follower(ctx: &Context<'_>) -> Follower {
    let robot = &ctx.snap.mission.robot;
    Follower { kinematics: robot.kinematics, limits: robot.limits, nominal_speed: robot.nominal_speed, dt: ctx.dt() }
}

/// The collision-free path the guide seed follows: from the robot through the reference's
/// waypoints ahead of the window's progress (the goal when none is), each leg routed around the
/// guide obstacles; and the way round the other side of the first obstacle the first leg bends
/// around.
///
/// The guide only seeds the horizon: it is built from the obstacles within reach, and legs that
/// start beyond reach are drawn straight (this bounds the work per replan whatever the map or
/// the reference holds). A leg without a route (every way blocked by gaps narrower than the
/// robot's width plus `2 d_min`) is drawn straight, and the route is marked unrouted.
fn guide_route(ctx: &Context<'_>, warm: &mut WarmStart) -> Route {
    let m = ctx.snap.mission;
    let inflation = ctx.collision.guide_inflation(&m.robot, &m.settings);
    let mut guide_obstacles = ctx.collision.guide_obstacles(&ctx.obstacles);
    guide_obstacles.extend(warm.blocked.iter().filter_map(|b| b.polygon()));
    let fp = fingerprint(&guide_obstacles, inflation);
    if warm.guide.as_ref().is_some_and(|g| g.fingerprint() != fp) {
        warm.guide = None;
    }
    let guide = warm.guide.get_or_insert_with(|| Guide::build(&guide_obstacles, inflation));
    let here = position(&ctx.snap.state.pose);
    let waypoints = waypoints(ctx);
    let mut points = vec![here];
    let mut alt_points: Option<Vec<Vec2>> = None;
    let mut routed = true;
    let mut bends = false;
    for (k, leg) in waypoints.windows(2).enumerate() {
        if (leg[0] - here).norm() > ctx.reach {
            points.push(leg[1]);
            alt_points.iter_mut().for_each(|a| a.push(leg[1]));
            continue;
        }
        let leg_path = guide.route(leg[0], leg[1]).unwrap_or_else(|| {
            routed = false;
            vec![leg[0], leg[1]]
        });
        if k == 0 {
            bends = leg_path.len() > 2;
            alt_points = guide.alternative(leg[0], leg[1], &leg_path);
        } else if let Some(a) = alt_points.as_mut() {
            a.extend(leg_path.iter().skip(1));
        }
        points.extend(leg_path.into_iter().skip(1));
    }
    let beyond: f64 = waypoints.get(1..).map_or(0.0, |w| w.windows(2).map(|p| (p[1] - p[0]).norm()).sum());
    let target = (waypoints.get(1).copied().unwrap_or(here), beyond);
    Route { path: Polyline::new(&points), alternative: alt_points.map(|a| Polyline::new(&a)), routed, bends, target }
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
) -> Vec<(SeedKind, Vec<Control>)> {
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
    vec![(SeedKind::Warm, c), (SeedKind::WarmBrake, braking)]
}

/// Scores every seed by its true merit (at the stage of the robot standing still with the
/// initial trust region) and keeps the first with the lowest among those that count: every
/// seed, or, when a seed without a safety violation makes at least `needed` progress, only the
/// seeds that do. A `forced` seed (the reverse manoeuvre) wins when it has no safety violation.
fn pick(
    ctx: &Context<'_>,
    seeds: Vec<(SeedKind, Vec<Control>)>,
    progress: &[f64],
    needed: f64,
    forced: Option<usize>,
) -> Choice {
    let s0 = ctx.snap.state.pose;
    let horizon = ctx.horizon();
    let standing = Iterate { states: vec![s0; horizon + 1], controls: vec![[0.0; 2]; horizon] };
    let probe = ctx.stage(&standing, ctx.settings().initial_trust());
    let scored: Vec<(SeedKind, Vec<Control>, f64, bool)> = seeds
        .into_iter()
        .map(|(name, controls)| {
            let (eval, _, merit) = ctx.evaluate(&probe, &controls);
            let safe = eval.guarded.iter().all(|c| *c >= ctx.safety.required);
            (name, controls, merit, safe)
        })
        .collect();
    let merits = scored.iter().map(|(name, _, merit, _)| (*name, *merit)).collect();
    let progresses = |k: usize| progress.get(k).is_some_and(|p| *p >= needed);
    let any_progress = scored.iter().enumerate().any(|(k, seed)| seed.3 && progresses(k));
    let mut best: Option<(usize, f64)> = None;
    for (k, seed) in scored.iter().enumerate() {
        if any_progress && !progresses(k) {
            continue;
        }
        if best.is_none_or(|(_, m)| seed.2.total_cmp(&m).is_lt()) {
            best = Some((k, seed.2));
        }
    }
    let k = match forced.filter(|&f| scored.get(f).is_some_and(|seed| seed.3)) {
        Some(f) => f,
        None => best.map_or(0, |(k, _)| k),
    };
    let mut scored = scored;
    let (name, controls, _, _) = scored.swap_remove(k.min(scored.len().saturating_sub(1)));
    Choice { name, controls, merits, routed: true, detour: false, route_to_go_m: None }
}
