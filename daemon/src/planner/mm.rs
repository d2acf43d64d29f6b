//! The majorization-minimization loop of one replan.
//!
//! 1. Context: obstacles within reach of the horizon, the reference window, the terms of the
//!    scheme, the learning stages.
//! 2. Seeds: the previous plan shifted by the elapsed steps (warm) and a pure-pursuit rollout of
//!    the guide path; the one with the lower true merit starts MM.
//! 3. Each MM iteration linearizes at the iterate (dynamics, collision normals from parry, rate
//!    surrogates), solves one conic program, rolls its controls out with the exact model and
//!    accepts the rollout only if the true merit (objective plus `rho * sum_h` of safety
//!    violations) does not increase; otherwise the trust region is halved. The merit is thus
//!    monotone by construction, and each accepted iterate is an exact trajectory.
//! 4. Stop when the relative merit change is below `objective_tolerance` and the surrogate gap
//!    below `gap_tolerance`, when the trust region collapses (no improving step: stationary), or
//!    at `max_mm_iterations` (then the plan is `Degraded`).
//! 5. Verify the final rollout against every obstacle of the snapshot with parry.

use std::time::Instant;

use clarabel::solver::{DefaultSettings, SolverStatus};

use super::guide::{follow, Follower, Guide};
use super::reference::{Polyline, ReferenceWindow};
use super::scheme::CollisionModel;
use super::verify::{self, braking_controls, verify};
use super::{Diagnostics, MmIteration, ObjectiveBreakdown, Plan, PlanOutcome, PlanStatus, Snapshot, WarmStart};
use crate::model::geometry::{distance, separation, ConvexPolygon2, Pose2, Vec2};
use crate::model::kinematics::{angle_diff, position, Control, State};
use crate::problem::builder::ProgramBuilder;
use crate::problem::terms::{
    collision_dual::CollisionDual, dynamics::Dynamics, input_bounds::InputBounds, learning::learning_scale,
    learning::Learning, link_rate::LinkRate, point_mass::PointMass, rate::Rate, safety_distance::SafetyDistance,
    smoothness::Smoothness, speed::Speed, tracking::Tracking, trust_region::TrustRegionBox,
};
use crate::problem::{
    CollisionPair, Evaluation, Iterate, Layout, LearningStage, SafetySpec, SensorStage, Stage, Term, TrustRegion,
};

/// Clearance added to the required distance inside the program, so that the exact rollout of a
/// plan whose rows are active still verifies (the rollout differs from the linearized model to
/// second order: about 1 cm at a 0.3 m trust region, see `kinematics` tests).
const VERIFY_MARGIN: f64 = 0.01;
/// Penalty per metre per step inside the margin band (`SafetySpec::band_penalty`): enough to keep
/// plans out of the band when the gain is small, far below the slack penalty below `required`.
const BAND_PENALTY: f64 = 10.0;
/// The trust region is not shrunk below this (metres); reaching it means no improving step.
const MIN_TRUST: f64 = 0.02;

/// Per-replan constants.
struct Context<'a> {
    snap: &'a Snapshot<'a>,
    obstacles: Vec<ConvexPolygon2>,
    window: ReferenceWindow,
    terms: Vec<Box<dyn Term>>,
    models: Vec<LearningStage>,
    learning_scale: f64,
    safety: SafetySpec,
    collision: CollisionModel,
}

/// Clarabel's settings for the MM subproblems.
///
/// Ruiz equilibration and iterative refinement are off. Measured on the 364 programs of a
/// factory closed-loop run (`examples/clarabel_settings_probe.rs`): with equilibration 20 of them
/// did not end `Solved` (each then cost a retry), none without it, and it cost 18 % more
/// interior-point iterations; refinement took 30 % of the time without changing a status.
/// Together off: 41 % less solver time, optimal values within 1.4e-5 relative. On 624 programs
/// of all five schemes on both built-in scenes: 35 % less time, 1 not `Solved` against 10,
/// optimal values within 7.6e-5 relative. Without
/// equilibration the tolerances apply to the program as stamped, which the terms keep in
/// metres, radians and normalised costs of order one.
fn clarabel_settings(max_step_fraction: f64) -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        max_step_fraction,
        max_iter: 100,
        tol_gap_abs: 1e-6,
        tol_gap_rel: 1e-6,
        tol_feas: 1e-6,
        equilibrate_enable: false,
        iterative_refinement_enable: false,
        ..DefaultSettings::default()
    }
}

fn finite_state(s: &super::RobotState) -> bool {
    s.pose.iter().chain(&s.control).all(|v| v.is_finite()) && s.time_s.is_finite()
}

/// Clamps controls into the box and rate limits, sequentially from `u_prev` (removes the
/// solver's last-digit violations; a no-op on feasible input).
fn project_controls(snap: &Snapshot<'_>, u_prev: Control, controls: &mut [Control]) {
    let lim = &snap.mission.robot.limits;
    let dt = snap.mission.settings.step_s;
    let mut prev = u_prev;
    for u in controls.iter_mut() {
        for i in 0..2 {
            let step = lim.rate[i] * dt;
            u[i] = u[i].clamp(prev[i] - step, prev[i] + step).clamp(lim.min[i], lim.max[i]);
        }
        prev = *u;
    }
}

fn build_terms(snap: &Snapshot<'_>) -> Vec<Box<dyn Term>> {
    let m = snap.mission;
    let w = &m.weights;
    let scheme = m.scheme;
    let mut terms: Vec<Box<dyn Term>> = vec![
        Box::new(Dynamics),
        Box::new(InputBounds),
        Box::new(TrustRegionBox),
        Box::new(SafetyDistance { reward: scheme.uses_safety_reward(), weight: w.safety }),
    ];
    match scheme.collision() {
        CollisionModel::PointMass => terms.push(Box::new(PointMass)),
        _ => terms.push(Box::new(CollisionDual)),
    }
    terms.push(Box::new(Tracking { weight: w.tracking, heading: w.heading }));
    terms.push(Box::new(Speed { weight: w.speed }));
    terms.push(Box::new(Smoothness { weight: w.smoothness }));
    let rate = scheme.uses_rate() && !m.sensors.is_empty();
    let learning = scheme.uses_learning() && !m.sensors.is_empty() && !m.models.is_empty();
    if rate || learning {
        terms.push(Box::new(LinkRate));
    }
    if rate {
        terms.push(Box::new(Rate { weight: w.rate }));
    }
    if learning {
        terms.push(Box::new(Learning { weight: w.learning }));
    }
    terms
}

impl Context<'_> {
    fn horizon(&self) -> usize {
        self.snap.mission.settings.horizon
    }

    fn dt(&self) -> f64 {
        self.snap.mission.settings.step_s
    }

    /// The stage at `iterate`: pairs kept where the constraint can bind within the trust region
    /// (the distance is 1-Lipschitz in position and `r_max`-Lipschitz in heading).
    fn stage(&self, iterate: &Iterate, trust: TrustRegion) -> Stage {
        let m = self.snap.mission;
        let st = &m.settings;
        let robot = &m.robot;
        let r_max = robot.radius();
        let reach = std::f64::consts::SQRT_2 * trust.position + r_max * trust.heading + st.prune_margin;
        let mut pairs = Vec::new();
        for (i, o) in self.obstacles.iter().enumerate() {
            let c = o.centroid();
            let r_o = o.radius_about(c);
            for h in 1..=self.horizon() {
                let s = iterate.states[h];
                match self.collision {
                    CollisionModel::PointMass => {
                        let d = position(&s) - c;
                        let gap = d.norm() - r_max - r_o;
                        if gap <= self.safety.required + self.safety.margin + reach {
                            let normal = if d.norm() > 1e-9 { d / d.norm() } else { Vec2::new(1.0, 0.0) };
                            pairs.push(CollisionPair { step: h, obstacle: i, normal });
                        }
                    }
                    _ => {
                        let sep = separation(&robot.footprint, Pose2::new(s[0], s[1], s[2]), o);
                        if sep.distance <= self.safety.d_max + self.safety.margin + reach {
                            pairs.push(CollisionPair { step: h, obstacle: i, normal: sep.normal });
                        }
                    }
                }
            }
        }
        let linked = if self.terms.iter().any(|t| t.name() == "link_rate") { m.sensors.len() } else { 0 };
        let sensors = m.sensors[..linked]
            .iter()
            .map(|sensor| {
                let reach = std::f64::consts::SQRT_2 * trust.position;
                let (surrogates, cuts) = (1..=self.horizon())
                    .map(|h| sensor.surrogate_with_cuts(position(&iterate.states[h]), reach, &m.link))
                    .unzip();
                SensorStage { position: sensor.position, model: sensor.model, surrogates, cuts }
            })
            .collect();
        let reference = self
            .window
            .poses
            .iter()
            .zip(&iterate.states[1..])
            .map(|(r, s)| [r[0], r[1], s[2] + angle_diff(r[2], s[2])])
            .collect();
        Stage {
            horizon: self.horizon(),
            dt: self.dt(),
            origin: position(&iterate.states[0]),
            kinematics: robot.kinematics,
            limits: robot.limits,
            u_prev: self.snap.state.control,
            iterate: iterate.clone(),
            reference,
            speeds: self.window.speeds.clone(),
            trust,
            footprint: robot.footprint.clone(),
            obstacles: self.obstacles.clone(),
            pairs,
            sensors,
            models: self.models.clone(),
            learning_scale: self.learning_scale,
            safety: self.safety,
        }
    }

    /// True values, objective and merit of the exact rollout of `controls`.
    fn evaluate(&self, stage: &Stage, controls: &[Control]) -> (Evaluation, ObjectiveBreakdown, f64) {
        let m = self.snap.mission;
        let robot = &m.robot;
        let states = robot.kinematics.rollout(self.snap.state.pose, controls, self.dt());
        let rates =
            m.sensors.iter().map(|s| states[1..].iter().map(|x| s.rate(position(x), &m.link)).collect()).collect();
        let clearance = super::verify::clearances(robot, &states, &self.obstacles);
        let guarded = match self.collision {
            CollisionModel::PointMass => {
                let r_max = robot.radius();
                states[1..]
                    .iter()
                    .map(|s| {
                        self.obstacles
                            .iter()
                            .map(|o| {
                                let c = o.centroid();
                                (position(s) - c).norm() - r_max - o.radius_about(c)
                            })
                            .fold(f64::INFINITY, f64::min)
                    })
                    .collect()
            }
            _ => clearance.clone(),
        };
        let eval = Evaluation { states, controls: controls.to_vec(), rates, clearance, guarded };
        let mut obj = ObjectiveBreakdown::default();
        for t in &self.terms {
            if let Some(v) = t.value(stage, &eval) {
                match t.name() {
                    "tracking" => obj.c0 = v,
                    "rate" => obj.c1 = v,
                    "learning" => obj.c2 = v,
                    "safety" => obj.c3 = v,
                    "speed" => obj.speed = v,
                    "smoothness" => obj.smoothness = v,
                    other => unreachable!("cost term {other} has no slot in the breakdown"),
                }
                obj.total += t.weight() * v;
            }
        }
        let merit = obj.total + eval.guarded.iter().map(|c| self.safety.penalty(*c)).sum::<f64>();
        (eval, obj, merit)
    }

    /// Largest `|Gamma - Gamma~|` over the steps of `eval` that lie in the same region as their
    /// iterate, with `Gamma~` the region-fixed surrogate without its cuts. A step that crossed a
    /// region boundary is left out (the rate jumps there, no smooth surrogate can match it, and
    /// the acceptance test already judged the jump), and so are the cuts, which by design
    /// under-rate the band in front of a region so that MM approaches its edge without crossing,
    /// and the steps on a region's edge whose surrogate takes the lower region's path loss.
    fn gap(&self, stage: &Stage, eval: &Evaluation) -> f64 {
        let m = self.snap.mission;
        let mut worst: f64 = 0.0;
        for (k, sensor) in stage.sensors.iter().enumerate() {
            for h in 1..=stage.horizon {
                let (z, z_star) = (position(&eval.states[h]), position(&stage.iterate.states[h]));
                if m.sensors[k].loss_at(z) != m.sensors[k].loss_at(z_star) {
                    continue;
                }
                // On a region's edge the surrogate deliberately takes the lower region's path loss
                // (`Sensor::surrogate_with_cuts`): a valid bound, not meant to be tight there.
                if sensor.surrogates[h - 1] != m.sensors[k].surrogate_at(z_star, &m.link) {
                    continue;
                }
                let g = sensor.surrogates[h - 1].value((z - sensor.position).norm());
                worst = worst.max((eval.rates[k][h - 1] - g).abs());
            }
        }
        worst
    }
}

/// One replan (see the module documentation).
pub(crate) fn plan(program: &mut ProgramBuilder, snap: &Snapshot<'_>, warm: &mut WarmStart) -> PlanOutcome {
    if !finite_state(&snap.state) {
        return bad_input("state has a NaN or infinite number");
    }
    // A measured control outside the box (odometry noise, a robot pushed) would make the rate
    // limit on u_0 - u_prev unsatisfiable: plan from the nearest control inside the box.
    let lim = &snap.mission.robot.limits;
    let mut state = snap.state;
    for i in 0..2 {
        state.control[i] = state.control[i].clamp(lim.min[i], lim.max[i]);
    }
    let clamped = Snapshot { state, ..*snap };
    let snap = &clamped;
    let m = snap.mission;
    let st = &m.settings;
    let robot = &m.robot;
    let (horizon, dt) = (st.horizon, st.step_s);
    if !finite_state(&snap.state) {
        return bad_input("state has a NaN or infinite number");
    }
    if horizon == 0 {
        return bad_input("horizon is 0");
    }
    let s0 = snap.state.pose;
    let pose0 = Pose2::new(s0[0], s0[1], s0[2]);
    let collision = m.scheme.collision();

    // Obstacles that cannot matter within the horizon are dropped.
    let v_reach = robot.limits.max[0].abs().max(robot.limits.min[0].abs()) * horizon as f64 * dt;
    let reach = v_reach + st.d_max.max(st.pmm_margin) + robot.radius() + st.prune_margin;
    let obstacles: Vec<ConvexPolygon2> =
        snap.obstacles.iter().filter(|o| distance(&robot.footprint, pose0, o) <= reach).cloned().collect();

    let path = Polyline::new(&m.reference);
    let decel = 0.5 * robot.limits.rate[0];
    let window =
        ReferenceWindow::sample(&path, position(&s0), warm.progress - 0.5, horizon, dt, robot.nominal_speed, decel);
    let models: Vec<LearningStage> = m
        .models
        .iter()
        .enumerate()
        .map(|(i, md)| LearningStage {
            a: md.a,
            b: md.b,
            samples_before: md.historical_samples + snap.ledger.samples_per_model.get(i).copied().unwrap_or(0.0),
            samples_per_rate_step: m.link.bandwidth_hz * dt / md.bits_per_sample,
        })
        .collect();
    let scale_inputs: Vec<(f64, f64, f64, f64)> = m
        .models
        .iter()
        .map(|md| (md.a, md.b, md.historical_samples, m.link.bandwidth_hz * dt / md.bits_per_sample))
        .collect();
    let (required, d_max) = match collision {
        CollisionModel::PointMass => (st.pmm_margin, st.pmm_margin),
        CollisionModel::DualFixed => (st.fixed_distance.max(st.d_min), st.fixed_distance.max(st.d_min)),
        CollisionModel::DualTimeVarying => (st.d_min, st.d_max.max(st.d_min)),
    };
    let safety = SafetySpec {
        required,
        d_max,
        margin: VERIFY_MARGIN,
        band_penalty: BAND_PENALTY,
        slack_penalty: st.slack_penalty,
    };
    let ctx = Context {
        snap,
        obstacles,
        window,
        terms: build_terms(snap),
        models,
        learning_scale: learning_scale(&scale_inputs, horizon),
        safety,
        collision,
    };

    // Seeds.
    let inflation = match collision {
        CollisionModel::PointMass => robot.radius() + st.pmm_margin,
        _ => robot.footprint.offsets().iter().copied().fold(f64::INFINITY, f64::min) + st.d_min,
    } + st.guide_margin;
    let guide_obstacles: Vec<ConvexPolygon2> = match collision {
        CollisionModel::PointMass => ctx.obstacles.iter().map(disc_polygon).collect(),
        _ => ctx.obstacles.clone(),
    };
    let fp = super::guide::fingerprint(&guide_obstacles, inflation);
    if warm.guide.as_ref().is_none_or(|g| g.fingerprint() != fp) {
        warm.guide = Some(Guide::build(&guide_obstacles, inflation));
    }
    let guide = warm.guide.as_ref().expect("just built");
    let mut waypoints = vec![position(&s0)];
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
    // The guide only seeds the horizon: it is built from the obstacles within reach, and legs
    // that start beyond reach are drawn straight (this bounds the work per replan whatever the
    // map or the reference holds).
    let mut guide_points = vec![position(&s0)];
    for leg in waypoints.windows(2) {
        if (leg[0] - position(&s0)).norm() <= reach {
            guide_points.extend(guide.path(leg[0], leg[1]).into_iter().skip(1));
        } else {
            guide_points.push(leg[1]);
        }
    }
    let follower =
        Follower { kinematics: robot.kinematics, limits: robot.limits, nominal_speed: robot.nominal_speed, dt };
    let guide_path = Polyline::new(&guide_points);
    let guide_controls = follow(&follower, &guide_path, s0, snap.state.control, horizon);
    let mut seeds: Vec<(&'static str, Vec<Control>)> = vec![("guide", guide_controls)];
    if let Some((t_prev, prev)) = &warm.previous {
        let shift = ((snap.state.time_s - t_prev) / dt).round().max(0.0) as usize;
        if shift < prev.len() {
            // The previous plan shifted by the elapsed steps; the steps it does not cover are
            // continued along the guide, so that the new tail does not run into what lies ahead.
            let mut c: Vec<Control> = prev[shift..].to_vec();
            project_controls(snap, snap.state.control, &mut c);
            let end = *robot.kinematics.rollout(s0, &c, dt).last().expect("non-empty");
            let last = *c.last().expect("non-empty");
            let missing = horizon - c.len();
            let mut braking = c.clone();
            braking.extend(braking_controls(robot, last, missing, dt));
            c.extend(follow(&follower, &guide_path, end, last, missing));
            seeds.push(("warm", c));
            // The same with a tail that brakes: often the safe choice when what lies beyond the
            // previous horizon is blocked.
            seeds.push(("warm-brake", braking));
        }
    }
    let probe =
        ctx.stage(&Iterate { states: vec![s0; horizon + 1], controls: vec![[0.0; 2]; horizon] }, initial_trust(st));
    let scored: Vec<(&'static str, Vec<Control>, f64)> = seeds
        .into_iter()
        .map(|(name, c)| {
            let merit = ctx.evaluate(&probe, &c).2;
            (name, c, merit)
        })
        .collect();
    let seed_merits: Vec<(String, f64)> = scored.iter().map(|(n, _, m)| (n.to_string(), *m)).collect();
    let (seed_name, seed_controls, _) =
        scored.into_iter().min_by(|a, b| a.2.total_cmp(&b.2)).expect("at least the guide seed");

    // MM.
    let mut trust = initial_trust(st);
    let mut iterate_controls = seed_controls;
    let mut iterate =
        Iterate { states: robot.kinematics.rollout(s0, &iterate_controls, dt), controls: iterate_controls.clone() };
    let mut stage = ctx.stage(&iterate, trust);
    let (mut eval, mut objective, mut merit) = ctx.evaluate(&stage, &iterate_controls);
    let mut diag = Diagnostics {
        seed: seed_name.to_string(),
        seeds: seed_merits,
        obstacles_in_reach: ctx.obstacles.len(),
        ..Default::default()
    };
    let mut converged = false;
    let mut any_solved = false;
    let mut infeasible = false;
    for _ in 0..st.max_mm_iterations {
        let it_start = Instant::now();
        program.clear();
        let mut layout = Layout::new(&stage, program);
        for t in &ctx.terms {
            t.stamp(&stage, &mut layout, program);
        }
        let size = program.size();
        let mut sol = program.solve(&clarabel_settings(0.99));
        let mut solver_ms = sol.as_ref().map_or(0.0, |s| s.solver_ms);
        if sol.as_ref().is_ok_and(|s| s.status == SolverStatus::InsufficientProgress || !s.usable()) {
            // Clarabel sometimes stalls on this family at the default step fraction; a shorter
            // step recovers it (FIELD-NOTES). Treat its status as data: retry, then degrade.
            sol = program.solve(&clarabel_settings(0.9));
            solver_ms += sol.as_ref().map_or(0.0, |s| s.solver_ms);
        }
        let (status_name, ip_iters) = match &sol {
            Ok(s) => (format!("{:?}", s.status), s.iterations),
            Err(e) => (format!("error: {e}"), 0),
        };
        let mut record = MmIteration {
            solver_status: status_name,
            solver_iterations: ip_iters,
            accepted: false,
            merit,
            objective: objective.total,
            predicted_merit: f64::NAN,
            surrogate_gap: f64::NAN,
            trust_position: trust.position,
            solve_ms: 0.0,
            solver_ms,
            size,
        };
        match sol {
            Ok(s) if s.usable() => {
                any_solved = true;
                record.predicted_merit = s.objective;
                // The program is tight at the iterate, so `merit - s.objective` is the decrease
                // it predicts; when that is negligible the iterate is stationary.
                let predicted_decrease = merit - s.objective;
                let mut controls = layout.controls_of(&s.x);
                project_controls(snap, snap.state.control, &mut controls);
                let (cand_eval, cand_obj, cand_merit) = ctx.evaluate(&stage, &controls);
                let gap = ctx.gap(&stage, &cand_eval);
                record.surrogate_gap = gap;
                if cand_merit <= merit + 1e-9 * merit.abs().max(1.0) {
                    let rel = (merit - cand_merit) / merit.abs().max(1.0);
                    record.accepted = true;
                    record.merit = cand_merit;
                    record.objective = cand_obj.total;
                    iterate_controls = controls;
                    iterate = Iterate { states: cand_eval.states.clone(), controls: iterate_controls.clone() };
                    eval = cand_eval;
                    objective = cand_obj;
                    merit = cand_merit;
                    if rel < st.objective_tolerance && gap < st.gap_tolerance {
                        converged = true;
                    }
                } else {
                    trust.position *= 0.5;
                    trust.heading *= 0.5;
                }
                if predicted_decrease < st.objective_tolerance * merit.abs().max(1.0) && gap < st.gap_tolerance {
                    converged = true;
                }
            }
            Ok(s) => {
                if matches!(s.status, SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible) {
                    infeasible = true;
                }
                trust.position *= 0.5;
                trust.heading *= 0.5;
            }
            Err(_) => {
                trust.position *= 0.5;
                trust.heading *= 0.5;
            }
        }
        record.solve_ms = it_start.elapsed().as_secs_f64() * 1e3;
        diag.iterations.push(record);
        // Stationary is not enough while the iterate still violates the required clearance:
        // keep iterating (up to the cap) to remove the violation.
        let safe = eval.guarded.iter().all(|c| *c >= ctx.safety.required);
        if trust.position < MIN_TRUST {
            converged = any_solved && safe;
            break;
        }
        if converged && safe {
            break;
        }
        converged = false;
        stage = ctx.stage(&iterate, trust);
    }
    diag.converged = converged;
    diag.objective = objective;

    // A robot already closer than d_min (pushed, or an obstacle appeared) may still move if its
    // plan never gets closer than it is now: the threshold is min(d_min, clearance now).
    let now = verify::clearances(robot, &[s0, s0], snap.obstacles)[0];
    let verification = verify(robot, &eval.states, snap.obstacles, st.d_min.min(now));
    let rates = eval.rates.clone();
    let (status, plan) = if verification.passed() && any_solved {
        let status = if converged { PlanStatus::Ok } else { PlanStatus::Degraded };
        (status, Plan { states: eval.states, controls: iterate_controls, clearance: verification.clearance, rates })
    } else {
        let status = if !any_solved || infeasible { PlanStatus::Infeasible } else { PlanStatus::Unsafe };
        (status, braking_plan(snap, &ctx))
    };
    warm.previous = Some((snap.state.time_s, plan.controls.clone()));
    warm.progress = ctx.window.progress;
    PlanOutcome { status, plan, diagnostics: diag }
}

fn initial_trust(st: &super::settings::PlannerSettings) -> TrustRegion {
    TrustRegion { position: st.trust_position_m, heading: st.trust_heading_rad }
}

fn braking_plan(snap: &Snapshot<'_>, ctx: &Context<'_>) -> Plan {
    let m = snap.mission;
    let controls = braking_controls(&m.robot, snap.state.control, ctx.horizon(), ctx.dt());
    let states: Vec<State> = m.robot.kinematics.rollout(snap.state.pose, &controls, ctx.dt());
    let clearance = super::verify::clearances(&m.robot, &states, snap.obstacles);
    let rates = m.sensors.iter().map(|s| states[1..].iter().map(|x| s.rate(position(x), &m.link)).collect()).collect();
    Plan { states, controls, clearance, rates }
}

/// A 16-gon circumscribing the obstacle's disc about its centroid (the PMM guide's obstacle).
fn disc_polygon(o: &ConvexPolygon2) -> ConvexPolygon2 {
    let c = o.centroid();
    let r = o.radius_about(c) / (std::f64::consts::PI / 16.0).cos();
    let pts: Vec<Vec2> = (0..16)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 16.0;
            c + Vec2::new(a.cos(), a.sin()) * r
        })
        .collect();
    ConvexPolygon2::new(&pts).expect("a regular polygon is convex")
}

fn bad_input(reason: &str) -> PlanOutcome {
    PlanOutcome {
        status: PlanStatus::BadInput(reason.to_string()),
        plan: Plan::default(),
        diagnostics: Diagnostics::default(),
    }
}
