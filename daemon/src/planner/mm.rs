//! The majorization-minimization loop of one replan.
//!
//! 1. Context: obstacles within reach of the horizon, the reference window, the terms of the
//!    scheme, the learning stages ([`super::context`]).
//! 2. Seeds: the previous plan shifted by the elapsed steps (warm) and a pure-pursuit rollout of
//!    the guide path; the one with the lower true merit starts MM ([`super::seeds`]).
//! 3. Each MM iteration linearizes at the iterate (dynamics, collision normals from parry, rate
//!    surrogates), solves one conic program, rolls its controls out with the exact model and
//!    accepts the rollout only if the true merit (objective plus `rho * sum_h` of safety
//!    violations) does not increase; otherwise the trust region is halved. The merit is thus
//!    monotone by construction, and each accepted iterate is an exact trajectory.
//! 4. Stop when the relative merit change is below `objective_tolerance` and the surrogate gap
//!    below `gap_tolerance`, when the trust region collapses (no improving step: stationary), or
//!    at `max_mm_iterations` (then the plan is `Degraded`), or when the deadline leaves no time
//!    for another iteration or its solve ([`super::deadline`]; `Degraded`, reason `deadline`: the iterate so
//!    far, the seed itself if no iteration ran, when it verifies).
//! 5. Verify the final rollout against every obstacle of the snapshot with parry, each as
//!    predicted to each step's time, at the steps and between them ([`super::between_steps`]);
//!    a plan that fails, or a replan without any solved program, publishes the braking plan, or
//!    an escape when a mover is predicted to strike the braking plan ([`super::fallback`]).
//!
//! A robot that touches or overlaps an obstacle at the measured state skips 2 to 5: it gets
//! `InCollision` and a recovery plan ([`super::recovery`]).

use std::time::Instant;

use super::context::{term_table, Context};
use super::deadline::Budget;
use super::fallback::fallback;
use super::progress::{Judged, Progress};
use super::reach::in_reach;
use super::recovery;
use super::reference::Polyline;
use super::seeds;
use super::settings::clarabel_settings;
use super::verify::{clearance_now, required_clearance, verify};
use super::{
    Diagnostics, MmIteration, ObjectiveBreakdown, Plan, PlanOutcome, PlanStatus, SeedKind, Snapshot, SolverOutcome,
};
use super::{RobotState, WarmStart};
use crate::model::geometry::ConvexPolygon2;
use crate::model::kinematics::{position, Control};
use crate::model::motion::motion_of;
use crate::problem::builder::{ConicSolution, ProgramBuilder, ProgramSize, SolveError};
use crate::problem::{Evaluation, Iterate, Layout, Stage, TrustRegion};
use std::borrow::Cow;

/// The trust region is not shrunk below this (metres); reaching it means no improving step.
const MIN_TRUST: f64 = 0.02;

/// One replan (see the module documentation) within `budget` ([`super::deadline`]).
pub(crate) fn replan(
    program: &mut ProgramBuilder,
    snap: &Snapshot<'_>,
    warm: &mut WarmStart,
    budget: &mut Budget,
) -> PlanOutcome {
    let admitted = match admit(snap) {
        Ok(admitted) => admitted,
        Err(reason) => return bad_input(&reason),
    };
    let snap = &admitted;
    let now = obstacles_now(snap);
    if recovery::in_collision(&snap.mission.robot, snap.state.pose, &now) {
        // Recovery plans against the obstacles where they are now.
        let still = Snapshot { obstacles: &now, motions: &[], obstacles_time_s: snap.state.time_s, ..*snap };
        let (name, plan) = recovery::recovery_plan(&still);
        warm.previous = Some((snap.state.time_s, plan.controls.clone()));
        let along_m = Polyline::new(&snap.mission.reference).project(position(&snap.state.pose), warm.progress - 0.5);
        let progress = warm.monitor.judge(snap, &Judged { along_m, route_to_go_m: None, routed: true });
        let diagnostics = Diagnostics { seed: name, progress, ..Default::default() };
        return PlanOutcome { status: PlanStatus::InCollision, plan, diagnostics };
    }
    let mut ctx = Context::new(snap, warm.progress, term_table(snap.mission));
    let seed = seeds::choose(&mut ctx, warm);
    let (routed, route_to_go_m) = (seed.routed, seed.route_to_go_m);
    let mut diag = Diagnostics {
        seed: seed.name,
        seeds: seed.merits,
        obstacles_in_reach: ctx.obstacles_in_reach(),
        detour: seed.detour,
        blocked_passages: warm.blocked.len(),
        ..Default::default()
    };
    if seed.name == SeedKind::Reverse {
        if let Some(plan) = scripted(&ctx, &seed.controls).map(|p| ctx.counting_the_far(p)) {
            warm.previous = Some((snap.state.time_s, plan.controls.clone()));
            warm.progress = ctx.window.progress;
            diag.progress = warm.monitor.judge(snap, &Judged { along_m: ctx.window.progress, route_to_go_m, routed });
            let status = stalled(PlanStatus::Degraded, &diag.progress);
            return PlanOutcome { status, plan, diagnostics: diag };
        }
    }
    let mut mm = Mm::start(&ctx, seed.controls);
    for _ in 0..ctx.settings().max_mm_iterations {
        if !budget.affords_iteration() {
            mm.cut_short = true;
            break;
        }
        let Some(record) = mm.iteration(&ctx, program, budget) else { break };
        budget.observe(record.solve_ms);
        diag.iterations.push(record);
        if mm.cut_short || mm.settle(&ctx) {
            break;
        }
    }
    diag.converged = mm.converged;
    diag.objective = mm.objective;
    diag.deadline.cut_short = mm.cut_short;
    let (status, plan) = match conclude(&ctx, mm, true, budget) {
        Verdict::Final(status, plan) => (status, plan),
        Verdict::Dips(mm, dips) => repair(&mut ctx, *mm, dips, program, &mut diag, budget),
    };
    let plan = ctx.counting_the_far(plan);
    diag.pairs_left_out = ctx.pairs_left_out.get();
    warm.previous = Some((snap.state.time_s, plan.controls.clone()));
    warm.progress = ctx.window.progress;
    diag.progress = warm.monitor.judge(snap, &Judged { along_m: ctx.window.progress, route_to_go_m, routed });
    let status = stalled(status, &diag.progress);
    PlanOutcome { status, plan, diagnostics: diag }
}

/// The plan of a scripted manoeuvre (the reverse manoeuvre, `super::reverse`), published as it
/// is when it verifies (`Degraded`: no MM ran, so nothing was optimised); `None` when it does
/// not, and MM starts from it instead. MM would undo it: every cost term pulls the horizon
/// forward, towards a goal the car cannot reach forward.
fn scripted(ctx: &Context<'_>, controls: &[Control]) -> Option<Plan> {
    let snap = ctx.snap;
    let m = snap.mission;
    let states = m.robot.kinematics.rollout(snap.state.pose, controls, ctx.dt());
    let now = clearance_now(&m.robot, snap.state.pose, &ctx.all);
    let threshold = required_clearance(ctx.settings().d_min, now);
    let verification = verify(&m.robot, &states, controls, ctx.dt(), &ctx.all, threshold);
    if !verification.passed() {
        return None;
    }
    let rates = m.rates_along(&states);
    Some(Plan { states, controls: controls.to_vec(), clearance: verification.clearance, rates })
}

/// A verified plan (`Ok` or `Degraded`) of a robot the monitor finds stalled is `Stalled`, with
/// the cause; every other status already says the plan is not one to follow as if all were well.
fn stalled(status: PlanStatus, progress: &Progress) -> PlanStatus {
    match (status, progress) {
        (PlanStatus::Ok | PlanStatus::Degraded, Progress::Stalled { cause }) => {
            PlanStatus::Stalled(format!("no progress towards the goal: {cause}"))
        }
        (status, _) => status,
    }
}

/// The snapshot to plan from, or why it cannot be planned from. A measured control outside the
/// box (odometry noise, a robot pushed) would make the rate limit on `u_0 - u_prev`
/// unsatisfiable: the snapshot's control is replaced by the nearest control inside the box.
/// Motions must be one per obstacle (or none), each valid, and the obstacles' time finite.
fn admit<'a>(snap: &Snapshot<'a>) -> Result<Snapshot<'a>, String> {
    const NOT_FINITE: &str = "state has a NaN or infinite number";
    if !finite_state(&snap.state) {
        return Err(NOT_FINITE.into());
    }
    admit_motions(snap)?;
    let lim = &snap.mission.robot.limits;
    let mut state = snap.state;
    for i in 0..2 {
        state.control[i] = state.control[i].clamp(lim.min[i], lim.max[i]);
    }
    if !finite_state(&state) {
        return Err(NOT_FINITE.into());
    }
    if snap.mission.settings.horizon == 0 {
        return Err("horizon is 0".into());
    }
    if snap.mission.reference.is_empty() {
        return Err("mission.reference is empty".into());
    }
    Ok(Snapshot { state, ..*snap })
}

/// The motions' part of admission: `motions` empty or one per obstacle, each valid (the error
/// names its index and field), `obstacles_time_s` finite.
fn admit_motions(snap: &Snapshot<'_>) -> Result<(), String> {
    if !snap.obstacles_time_s.is_finite() {
        return Err("obstacles_time_s is not a finite number".into());
    }
    if !snap.motions.is_empty() && snap.motions.len() != snap.obstacles.len() {
        return Err(format!("motions has {} entries for {} obstacles", snap.motions.len(), snap.obstacles.len()));
    }
    for (i, m) in snap.motions.iter().enumerate() {
        m.validate().map_err(|e| format!("motions[{i}]: {e}"))?;
    }
    Ok(())
}

/// The obstacles not out of reach (`reach.rs`) at the state's time: the snapshot's own when
/// every obstacle is in reach and none moves, else each predicted to `state.time_s`.
fn obstacles_now<'a>(snap: &Snapshot<'a>) -> Cow<'a, [ConvexPolygon2]> {
    let near = in_reach(snap, 0.0).indices;
    if near.len() == snap.obstacles.len() && snap.motions.iter().all(|m| !m.moves()) {
        return Cow::Borrowed(snap.obstacles);
    }
    let lead = snap.state.time_s - snap.obstacles_time_s;
    let at = |i: usize| snap.obstacles.get(i).map(|o| motion_of(snap.motions, i).predict(o, lead));
    Cow::Owned(near.into_iter().filter_map(at).collect())
}

fn finite_state(s: &RobotState) -> bool {
    s.pose.iter().chain(&s.control).all(|v| v.is_finite()) && s.time_s.is_finite()
}

/// The state of the MM loop: the iterate, the stage at it, its true values, and how the loop
/// has gone so far.
struct Mm {
    trust: TrustRegion,
    iterate: Iterate,
    stage: Stage,
    /// The iterate or the trust region changed since `stage` was made: the next iteration makes
    /// it anew before stamping (not before: a deadline may not leave time for that iteration).
    restage: bool,
    eval: Evaluation,
    objective: ObjectiveBreakdown,
    merit: f64,
    converged: bool,
    any_solved: bool,
    infeasible: bool,
    /// The deadline stopped MM: an iteration was not started, its program not solved (predicted
    /// not to fit), or Clarabel was stopped at the deadline's instant.
    cut_short: bool,
}

impl Mm {
    /// The loop at the exact rollout of the seed's controls, with the initial trust region.
    fn start(ctx: &Context<'_>, controls: Vec<Control>) -> Self {
        let trust = ctx.settings().initial_trust();
        let states = ctx.snap.mission.robot.kinematics.rollout(ctx.snap.state.pose, &controls, ctx.dt());
        let iterate = Iterate { states, controls };
        let stage = ctx.stage(&iterate, trust);
        let (eval, objective, merit) = ctx.evaluate(&stage, &iterate.controls);
        Mm {
            trust,
            iterate,
            stage,
            restage: false,
            eval,
            objective,
            merit,
            converged: false,
            any_solved: false,
            infeasible: false,
            cut_short: false,
        }
    }

    /// One MM iteration: stamps and solves the program at the stage, then accepts or rejects
    /// its step. Returns the iteration's record, or `None` (cut short) when the budget says the
    /// stamped program's solve would not fit ([`Budget::affords_solve`]).
    fn iteration(
        &mut self,
        ctx: &Context<'_>,
        program: &mut ProgramBuilder,
        budget: &mut Budget,
    ) -> Option<MmIteration> {
        let started = Instant::now();
        if self.restage {
            self.stage = ctx.stage(&self.iterate, self.trust);
            self.restage = false;
        }
        let (layout, size) = stamp(ctx, &self.stage, program);
        if !budget.affords_solve(size.work_units()) {
            self.cut_short = true;
            return None;
        }
        let (sol, solver_ms) = solve(program, size.work_units(), budget);
        let solved = Instant::now();
        let (solver_status, solver_iterations) = match &sol {
            Ok(s) => (SolverOutcome::Status(s.status), s.iterations),
            Err(SolveError::Setup(e)) => (SolverOutcome::Error(e.to_string()), 0),
        };
        let mut record = MmIteration {
            solver_status,
            solver_iterations,
            accepted: false,
            merit: self.merit,
            objective: self.objective.total,
            predicted_merit: f64::NAN,
            surrogate_gap: f64::NAN,
            trust_position: self.trust.position,
            solve_ms: 0.0,
            solver_ms,
            size,
        };
        match sol {
            Ok(s) if s.usable() => self.step(ctx, &layout, &s, &mut record),
            Ok(_) => {
                if record.solver_status.is_infeasible() {
                    self.infeasible = true;
                }
                if record.solver_status.stopped_by_deadline() {
                    self.cut_short = true;
                }
                self.shrink();
            }
            Err(_) => self.shrink(),
        }
        budget.observe_evaluation(solved.elapsed().as_secs_f64() * 1e3, size.work_units());
        record.solve_ms = started.elapsed().as_secs_f64() * 1e3;
        Some(record)
    }

    /// Rolls the solution's controls out and accepts the rollout when its true merit does not
    /// increase (otherwise shrinks the trust region); marks the loop converged when the merit
    /// change, or the decrease the program predicts, is negligible and the surrogate gap small.
    fn step(&mut self, ctx: &Context<'_>, layout: &Layout, s: &ConicSolution, record: &mut MmIteration) {
        let st = ctx.settings();
        self.any_solved = true;
        record.predicted_merit = s.objective;
        // The program is tight at the iterate, so `merit - s.objective` is the decrease it
        // predicts; when that is negligible the iterate is stationary.
        let predicted_decrease = self.merit - s.objective;
        let mut controls = layout.controls_of(&s.x);
        ctx.project(&mut controls);
        let (cand_eval, cand_obj, cand_merit) = ctx.evaluate(&self.stage, &controls);
        let gap = ctx.gap(&self.stage, &cand_eval);
        record.surrogate_gap = gap;
        let merit = self.merit;
        if cand_merit <= merit + 1e-9 * merit.abs().max(1.0) {
            let rel = (merit - cand_merit) / merit.abs().max(1.0);
            record.accepted = true;
            record.merit = cand_merit;
            record.objective = cand_obj.total;
            self.iterate = Iterate { states: cand_eval.states.clone(), controls };
            self.eval = cand_eval;
            self.objective = cand_obj;
            self.merit = cand_merit;
            if rel < st.objective_tolerance && gap < st.gap_tolerance {
                self.converged = true;
            }
        } else {
            self.shrink();
        }
        if predicted_decrease < st.objective_tolerance * self.merit.abs().max(1.0) && gap < st.gap_tolerance {
            self.converged = true;
        }
    }

    /// Halves the trust region.
    fn shrink(&mut self) {
        self.trust.position *= 0.5;
        self.trust.heading *= 0.5;
    }

    /// After an iteration: whether the loop stops (else the next iteration makes its stage).
    /// Stationary is not enough while the iterate still violates the required clearance: the
    /// loop goes on (up to the cap) to remove the violation.
    fn settle(&mut self, ctx: &Context<'_>) -> bool {
        let safe = self.eval.guarded.iter().all(|c| *c >= ctx.safety.required);
        if self.trust.position < MIN_TRUST {
            self.converged = self.any_solved && safe;
            return true;
        }
        if self.converged && safe {
            return true;
        }
        self.converged = false;
        self.restage = true;
        false
    }
}

/// Stamps every term of the scheme, in order, into a cleared program at `stage`.
fn stamp(ctx: &Context<'_>, stage: &Stage, program: &mut ProgramBuilder) -> (Layout, ProgramSize) {
    program.clear();
    let mut layout = Layout::new(stage, program);
    for t in &ctx.terms {
        t.stamp(stage, &mut layout, program);
    }
    (layout, program.size())
}

/// Solves the program within what is left of the budget; a solve that stalls or ends without a
/// usable point is retried once at a shorter step fraction (Clarabel sometimes stalls on this
/// family at the default one), unless the first was stopped for the deadline. Returns the last
/// solve and Clarabel's time over both, milliseconds.
fn solve(program: &ProgramBuilder, units: usize, budget: &mut Budget) -> (Result<ConicSolution, SolveError>, f64) {
    let mut sol = program.solve_until(&clarabel_settings(0.99), budget.solver_stop_at(units));
    observe_solve(budget, &sol, units);
    let mut solver_ms = sol.as_ref().map_or(0.0, |s| s.solver_ms);
    let outcome = |s: &ConicSolution| SolverOutcome::Status(s.status);
    let retry = |s: &ConicSolution| outcome(s).made_insufficient_progress() || !s.usable();
    if sol.as_ref().is_ok_and(|s| retry(s) && !outcome(s).stopped_by_deadline()) {
        sol = program.solve_until(&clarabel_settings(0.9), budget.solver_stop_at(units));
        observe_solve(budget, &sol, units);
        solver_ms += sol.as_ref().map_or(0.0, |s| s.solver_ms);
    }
    (sol, solver_ms)
}

fn observe_solve(budget: &mut Budget, sol: &Result<ConicSolution, SolveError>, units: usize) {
    if let Ok(s) = sol {
        budget.observe_solve(s.solver_ms, s.iterations, units);
    }
}

/// MM iterations spent on repairing a plan that dips below `d_min` between two steps.
const REPAIR_ITERATIONS: usize = 4;
/// Rounds of repair (each adds the allowances the last plan still lacks).
const REPAIR_ROUNDS: usize = 3;

/// How a replan's final iterate fares in verification.
enum Verdict {
    /// The status and the plan to publish.
    Final(PlanStatus, Plan),
    /// Every step verifies but some intervals between steps do not: the pairs, each with the
    /// clearance its steps need on top (`Verification::interval_shortfalls`).
    Dips(Box<Mm>, Vec<(usize, usize, f64)>),
}

/// The status and the plan: the final iterate when it verifies against every obstacle of the
/// snapshot (as predicted, at every step and between the steps) and some program was solved,
/// the braking plan otherwise. With `repair`, a plan that fails between the steps only is handed
/// back for [`repair`] instead.
///
/// A robot already closer than `d_min` (pushed, or an obstacle appeared) but not touching may
/// still move if its plan never gets closer than it is now, to within the between-step check's
/// resolution ([`required_clearance`]). (A robot touching or overlapping an obstacle never gets
/// here: [`recovery`].)
fn conclude(ctx: &Context<'_>, mm: Mm, repair: bool, budget: &mut Budget) -> Verdict {
    let started = Instant::now();
    let snap = ctx.snap;
    let robot = &snap.mission.robot;
    let now = clearance_now(robot, snap.state.pose, &ctx.all);
    let threshold = required_clearance(ctx.settings().d_min, now);
    let verification = verify(robot, &mm.eval.states, &mm.iterate.controls, ctx.dt(), &ctx.all, threshold);
    budget.observe_verification(started.elapsed().as_secs_f64() * 1e3);
    // Under a deadline the seed itself (an exact rollout) is a plan when it verifies.
    if verification.passed() && (mm.any_solved || mm.cut_short) {
        let status = if mm.converged && !mm.cut_short { PlanStatus::Ok } else { PlanStatus::Degraded };
        let Evaluation { states, rates, .. } = mm.eval;
        let plan = Plan { states, controls: mm.iterate.controls, clearance: verification.clearance, rates };
        return Verdict::Final(status, plan);
    }
    if repair && mm.any_solved && verification.failing_steps.is_empty() {
        let dips = verification.interval_shortfalls(
            robot,
            &mm.eval.states,
            &mm.iterate.controls,
            ctx.dt(),
            &ctx.all,
            threshold,
        );
        if !dips.is_empty() {
            return Verdict::Dips(Box::new(mm), dips);
        }
    }
    // Without a solved program the verdict is `Infeasible`, unless the deadline stopped MM first:
    // then it is the seed that failed verification (`Unsafe`).
    let unsolved = !mm.any_solved && !mm.cut_short;
    let status = if unsolved || mm.infeasible { PlanStatus::Infeasible } else { PlanStatus::Unsafe };
    let optimised = mm.any_solved.then_some(mm.iterate.controls.as_slice());
    let (status, plan) = fallback(ctx, status, optimised);
    Verdict::Final(status, plan)
}

/// A plan that keeps `d_min` at every step but dips below it between two (the program
/// constrains the steps only): the obstacles of the refused intervals ask the clearance the dip
/// lacks (plus 2 mm) more at both steps of the interval, and MM goes on from the plan for at
/// most [`REPAIR_ITERATIONS`]; up to [`REPAIR_ROUNDS`] times, the allowances adding up. What
/// it ends with is verified as any plan, and braking is the answer if it still fails. Runs only
/// where the plan would otherwise be `Unsafe`.
fn repair(
    ctx: &mut Context<'_>,
    mut mm: Mm,
    mut dips: Vec<(usize, usize, f64)>,
    program: &mut ProgramBuilder,
    diag: &mut Diagnostics,
    budget: &mut Budget,
) -> (PlanStatus, Plan) {
    for round in 1..=REPAIR_ROUNDS {
        diag.repair_rounds = round;
        for &(i, h, extra) in &dips {
            if let Some(j) = ctx.kept.iter().position(|&k| k == i) {
                if let Some(track) = ctx.obstacles.get_mut(j) {
                    track.add_allowance(h - 1, extra);
                    track.add_allowance(h, extra);
                }
            }
        }
        let mut again = Mm::start(ctx, mm.iterate.controls);
        again.any_solved = true;
        for _ in 0..REPAIR_ITERATIONS {
            if !budget.affords_iteration() {
                again.cut_short = true;
                break;
            }
            let Some(record) = again.iteration(ctx, program, budget) else { break };
            budget.observe(record.solve_ms);
            diag.iterations.push(record);
            if again.cut_short || again.settle(ctx) {
                break;
            }
        }
        diag.converged = again.converged;
        diag.objective = again.objective;
        diag.deadline.cut_short |= again.cut_short;
        let more = round < REPAIR_ROUNDS && !again.cut_short;
        match conclude(ctx, again, more, budget) {
            Verdict::Final(status, plan) => return (status, plan),
            Verdict::Dips(next, more) => (mm, dips) = (*next, more),
        }
    }
    fallback(ctx, PlanStatus::Unsafe, Some(&mm.iterate.controls))
}

fn bad_input(reason: &str) -> PlanOutcome {
    PlanOutcome {
        status: PlanStatus::BadInput(reason.to_string()),
        plan: Plan::default(),
        diagnostics: Diagnostics::default(),
    }
}
