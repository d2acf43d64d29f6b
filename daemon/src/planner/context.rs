//! The per-replan context: what stays fixed while MM iterates (the obstacles within reach, the
//! reference window, the scheme's terms, the learning stages and scale, the safety spec), and
//! what is computed from it at an iterate: the stage a program is stamped from, the true values
//! of a trajectory, and the surrogate gap.

use super::mission::Mission;
use super::reach::{in_reach, InReach};
use super::reference::{Polyline, ReferenceWindow};
use super::scheme::CollisionModel;
use super::settings::PlannerSettings;
use super::verify;
use super::{ObjectiveBreakdown, Snapshot};
use crate::model::geometry::{distance, Pose2};
use crate::model::kinematics::{angle_diff, position, Control};
use crate::model::lanes::LaneMap;
use crate::model::motion::{motion_of, ObstacleTrack};
use crate::problem::terms::{
    learning_scale, Dynamics, InputBounds, Learning, LinkRate, Rate, SafetyDistance, Smoothness, Speed, Terminal,
    Tracking, TrustRegionBox,
};
use crate::problem::{Evaluation, Iterate, LearningStage, SafetySpec, SensorStage, Stage, Term, TrustRegion};

/// Per-replan constants.
pub(crate) struct Context<'a> {
    /// The snapshot planned from (its control already inside the box).
    pub(crate) snap: &'a Snapshot<'a>,
    /// Every obstacle of the snapshot not out of reach (`reach.rs`), predicted along the horizon:
    /// what the plan is verified against.
    pub(crate) all: Vec<ObstacleTrack>,
    /// For each of `all`, its index in the snapshot (what statuses and reasons name).
    pub(crate) all_index: Vec<usize>,
    /// A lower bound on the clearance to the obstacles out of reach (infinite: none).
    pub(crate) far_clearance: f64,
    /// The obstacles that can matter within the horizon.
    pub(crate) obstacles: Vec<ObstacleTrack>,
    /// For each of `obstacles`, its index in `all`.
    pub(crate) kept: Vec<usize>,
    /// Distance from the robot within which obstacles are kept, metres.
    pub(crate) reach: f64,
    /// The part of the reference tracked in this replan.
    pub(crate) window: ReferenceWindow,
    /// The scheme's terms, in stamping order.
    pub(crate) terms: Vec<Box<dyn Term>>,
    models: Vec<LearningStage>,
    learning_scale: f64,
    /// The clearance required and how shortfalls are charged.
    pub(crate) safety: SafetySpec,
    /// The scheme's collision model.
    pub(crate) collision: CollisionModel,
    /// The most (obstacle, step) pairs any stage of this replan left out for
    /// `max_pairs_per_step` (reported in the diagnostics).
    pub(crate) pairs_left_out: std::cell::Cell<usize>,
}

impl<'a> Context<'a> {
    /// The context of a replan from `snap` with the given terms, the reference window starting
    /// half a metre behind the previous `progress`. Obstacles farther from the footprint than
    /// the horizon can drive (plus the largest safety distance, the robot's radius and the
    /// pruning margin) are dropped; a moving obstacle is measured by the area it sweeps over
    /// the horizon (plus its largest uncertainty margin), a static one by its shape.
    pub(crate) fn new(snap: &'a Snapshot<'a>, progress: f64, terms: Vec<Box<dyn Term>>) -> Self {
        let m = snap.mission;
        let st = &m.settings;
        let robot = &m.robot;
        let (horizon, dt) = (st.horizon, st.step_s);
        let s0 = snap.state.pose;
        let pose0 = Pose2::new(s0[0], s0[1], s0[2]);
        let collision = m.scheme.collision();

        let v_reach = robot.limits.max[0].abs().max(robot.limits.min[0].abs()) * horizon as f64 * dt;
        let reach = v_reach + st.d_max.max(st.pmm_margin) + robot.radius() + st.prune_margin;
        let near = in_reach(snap, reach);
        let tracks = predicted(snap, &near);
        let kept: Vec<usize> = (0..tracks.len())
            .filter(|&j| {
                let (swept, extra) = tracks[j].track.swept();
                !tracks[j].repeat && distance(&robot.footprint, pose0, &swept) <= reach + extra
            })
            .collect();
        let all_index: Vec<usize> = tracks.iter().map(|p| p.index).collect();
        let all: Vec<ObstacleTrack> = tracks.into_iter().map(|p| p.track).collect();
        let obstacles: Vec<ObstacleTrack> = kept.iter().map(|&i| all[i].clone()).collect();

        let path = Polyline::new(&m.reference);
        let decel = 0.5 * robot.limits.rate[0];
        let window =
            ReferenceWindow::sample(&path, position(&s0), progress - 0.5, horizon, dt, robot.nominal_speed, decel);
        Context {
            snap,
            far_clearance: near.far_clearance,
            all_index,
            all,
            obstacles,
            kept,
            reach,
            window,
            terms,
            models: learning_stages(snap),
            learning_scale: mission_learning_scale(snap),
            safety: collision.safety_spec(st),
            collision,
            pairs_left_out: std::cell::Cell::new(0),
        }
    }

    /// How many of the snapshot's obstacles the program sees (a mover's lane turns are more
    /// tracks of one obstacle).
    pub(crate) fn obstacles_in_reach(&self) -> usize {
        let mut seen: Vec<usize> = self.kept.iter().filter_map(|&j| self.all_index.get(j).copied()).collect();
        seen.sort_unstable();
        seen.dedup();
        seen.len()
    }

    /// `plan` with its clearances no higher than the bound on the obstacles out of reach.
    pub(crate) fn counting_the_far(&self, mut plan: super::Plan) -> super::Plan {
        plan.clearance.iter_mut().for_each(|c| *c = c.min(self.far_clearance));
        plan
    }

    /// Tracks `path` (the guide's) instead of the reference in this replan: the window's poses
    /// and speeds are sampled along it from the robot; its `progress` stays the reference's.
    pub(crate) fn detour(&mut self, path: &Polyline) {
        let m = self.snap.mission;
        let robot = &m.robot;
        let (horizon, dt) = (m.settings.horizon, m.settings.step_s);
        let decel = 0.5 * robot.limits.rate[0];
        let here = position(&self.snap.state.pose);
        let progress = self.window.progress;
        self.window = ReferenceWindow::sample(path, here, 0.0, horizon, dt, robot.nominal_speed, decel);
        self.window.progress = progress;
    }

    /// The planner's settings.
    pub(crate) fn settings(&self) -> &PlannerSettings {
        &self.snap.mission.settings
    }

    /// Horizon H.
    pub(crate) fn horizon(&self) -> usize {
        self.snap.mission.settings.horizon
    }

    /// Step T0, seconds.
    pub(crate) fn dt(&self) -> f64 {
        self.snap.mission.settings.step_s
    }

    /// Clamps controls into the box and rate limits, sequentially from the control applied now
    /// (removes the solver's last-digit violations; a no-op on feasible input).
    pub(crate) fn project(&self, controls: &mut [Control]) {
        let lim = &self.snap.mission.robot.limits;
        let dt = self.dt();
        let mut prev = self.snap.state.control;
        for u in controls.iter_mut() {
            for i in 0..2 {
                let step = lim.rate[i] * dt;
                u[i] = u[i].clamp(prev[i] - step, prev[i] + step).clamp(lim.min[i], lim.max[i]);
            }
            prev = *u;
        }
    }

    /// The stage at `iterate`: pairs kept where the constraint can bind within the trust region
    /// (the distance is 1-Lipschitz in position and `r_max`-Lipschitz in heading).
    pub(crate) fn stage(&self, iterate: &Iterate, trust: TrustRegion) -> Stage {
        let m = self.snap.mission;
        let st = &m.settings;
        let robot = &m.robot;
        let r_max = robot.radius();
        let reach = std::f64::consts::SQRT_2 * trust.position + r_max * trust.heading + st.prune_margin;
        let cap = st.max_pairs_per_step;
        let between = st.between_step_rows.then_some(self.dt());
        let (pairs, left_out) =
            self.collision.pairs(robot, &self.obstacles, &iterate.states, &self.safety, (reach, between), cap);
        self.pairs_left_out.set(self.pairs_left_out.get().max(left_out));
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
            sensors: self.sensor_stages(iterate, trust),
            models: self.models.clone(),
            learning_scale: self.learning_scale,
            safety: self.safety,
        }
    }

    /// The sensors' rate surrogates and region cuts at `iterate`, when a term reads them (none
    /// otherwise).
    fn sensor_stages(&self, iterate: &Iterate, trust: TrustRegion) -> Vec<SensorStage> {
        let m = self.snap.mission;
        let linked = if self.terms.iter().any(|t| t.needs_surrogates()) { m.sensors.len() } else { 0 };
        m.sensors[..linked]
            .iter()
            .map(|sensor| {
                let reach = std::f64::consts::SQRT_2 * trust.position;
                let (surrogates, cuts) = (1..=self.horizon())
                    .map(|h| sensor.surrogate_with_cuts(position(&iterate.states[h]), reach, &m.link))
                    .unzip();
                SensorStage { position: sensor.position, model: sensor.model, surrogates, cuts }
            })
            .collect()
    }

    /// True values, objective and merit of the exact rollout of `controls`.
    pub(crate) fn evaluate(&self, stage: &Stage, controls: &[Control]) -> (Evaluation, ObjectiveBreakdown, f64) {
        let m = self.snap.mission;
        let robot = &m.robot;
        let states = robot.kinematics.rollout(self.snap.state.pose, controls, self.dt());
        let rates = m.rates_along(&states);
        let clearance = verify::clearances(robot, &states, &self.obstacles);
        let guarded = self.collision.guarded(robot, &states, &self.obstacles, &clearance);
        let eval = Evaluation { states, controls: controls.to_vec(), rates, clearance, guarded };
        let mut obj = ObjectiveBreakdown::default();
        for t in &self.terms {
            if let Some(v) = t.value(stage, &eval) {
                obj.add(t.slot(), v, t.weight());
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
    pub(crate) fn gap(&self, stage: &Stage, eval: &Evaluation) -> f64 {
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

/// One predicted track of an obstacle of the snapshot.
struct Predicted {
    track: ObstacleTrack,
    /// The snapshot index of the obstacle it predicts.
    index: usize,
    /// Whether that obstacle repeats an earlier one (`reach.rs`): verified against, planned once.
    repeat: bool,
}

/// The obstacles of the snapshot within reach with their motions, predicted to the steps
/// `0..=H`: step `h` is `state.time_s + h T0 - obstacles_time_s` after the obstacles' sample.
/// Then, for each mover on one of the mission's lanes, one more track per turn it may take
/// within the horizon (`model::lanes`).
fn predicted(snap: &Snapshot<'_>, near: &InReach) -> Vec<Predicted> {
    let st = &snap.mission.settings;
    let lead = snap.state.time_s - snap.obstacles_time_s;
    let mut out = Vec::with_capacity(near.indices.len());
    for (j, &index) in near.indices.iter().enumerate() {
        let Some(o) = snap.obstacles.get(index) else { continue };
        let motion = motion_of(snap.motions, index);
        let repeat = near.repeats.get(j).copied().unwrap_or(false);
        out.push(Predicted { track: ObstacleTrack::new(o, motion, lead, st.step_s, st.horizon), index, repeat });
    }
    if snap.mission.lanes.is_empty() {
        return out;
    }
    let lanes = LaneMap::new(&snap.mission.lanes);
    // The horizon's last step is `lead + H T0` after the sample: no turn beyond it is predicted.
    let look_ahead = (lead + st.horizon as f64 * st.step_s).max(0.0);
    let movers: Vec<(usize, bool)> = out.iter().map(|p| (p.index, p.repeat)).collect();
    for (index, repeat) in movers {
        let (Some(o), motion) = (snap.obstacles.get(index), motion_of(snap.motions, index)) else { continue };
        for turn in lanes.turns_ahead(o.centroid(), motion.velocity, motion.velocity.norm() * look_ahead) {
            let track = ObstacleTrack::turning(o, motion, turn, lead, st.step_s, st.horizon);
            out.push(Predicted { track, index, repeat });
        }
    }
    out
}

/// What the learning term needs of each model: its curve, the samples so far (historical plus
/// collected on this mission) and the samples one unit of spectral efficiency brings per step.
fn learning_stages(snap: &Snapshot<'_>) -> Vec<LearningStage> {
    let m = snap.mission;
    let dt = m.settings.step_s;
    m.models
        .iter()
        .enumerate()
        .map(|(i, md)| LearningStage {
            a: md.a,
            b: md.b,
            samples_before: md.historical_samples + snap.ledger.samples_per_model.get(i).copied().unwrap_or(0.0),
            samples_per_rate_step: m.link.bandwidth_hz * dt / md.bits_per_sample,
        })
        .collect()
}

/// The learning term's scale `S2`, fixed for the mission (it reads the historical samples only).
fn mission_learning_scale(snap: &Snapshot<'_>) -> f64 {
    let m = snap.mission;
    let dt = m.settings.step_s;
    let scale_inputs: Vec<(f64, f64, f64, f64)> = m
        .models
        .iter()
        .map(|md| (md.a, md.b, md.historical_samples, m.link.bandwidth_hz * dt / md.bits_per_sample))
        .collect();
    learning_scale(&scale_inputs, m.settings.horizon)
}

/// The terms of the mission's programs, in stamping order (the order fixes the program's
/// variable order, and with it the solver's path): dynamics, input bounds, trust region, safety
/// distance, the collision model's rows, tracking, speed, smoothness, and, when the scheme uses
/// them and the mission has sensors (and models), the rate link, C1 and C2. The link comes
/// before the terms that read it.
///
/// The weights go in divided by [`Weights::objective_scale`](super::settings::Weights::objective_scale)
/// (1 for the defaults).
pub(crate) fn term_table(m: &Mission) -> Vec<Box<dyn Term>> {
    let w = &m.weights.scaled();
    let scheme = m.scheme;
    let mut terms: Vec<Box<dyn Term>> = vec![
        Box::new(Dynamics),
        Box::new(InputBounds),
        Box::new(TrustRegionBox),
        Box::new(SafetyDistance { reward: scheme.uses_safety_reward(), weight: w.safety }),
        scheme.collision().term(),
        Box::new(Tracking { weight: w.tracking, heading: w.heading }),
        Box::new(Terminal { weight: w.tracking, tolerance: m.goal_tolerance }),
        Box::new(Speed { weight: w.speed }),
        Box::new(Smoothness { weight: w.smoothness }),
    ];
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::builder::{Affine, ProgramBuilder};
    use crate::problem::{CostSlot, Layout};
    use crate::scenario::Scenario;

    /// A cost term that exists only here: the mean speed over the horizon, weighted.
    struct MeanSpeed {
        weight: f64,
    }

    impl Term for MeanSpeed {
        fn name(&self) -> &'static str {
            "mean_speed"
        }

        fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
            for u in &layout.controls {
                program.affine_cost(&Affine::var(u[0], 1.0), self.weight / stage.horizon as f64);
            }
        }

        fn value(&self, stage: &Stage, eval: &Evaluation) -> Option<f64> {
            Some(eval.controls.iter().map(|u| u[0]).sum::<f64>() / stage.horizon as f64)
        }

        fn weight(&self) -> f64 {
            self.weight
        }
    }

    #[test]
    fn a_new_cost_term_adds_its_weighted_value_and_nothing_else() {
        let sc = Scenario::load("factory").expect("the built-in scenario is valid");
        let m = &sc.mission;
        let ledger = m.empty_ledger();
        let state = sc.start_state();
        let snap = Snapshot::new(state, &sc.obstacles, m, &ledger);

        let base = Context::new(&snap, 0.0, term_table(m));
        let mut terms = term_table(m);
        terms.push(Box::new(MeanSpeed { weight: 0.3 }));
        let extended = Context::new(&snap, 0.0, terms);

        let h = m.settings.horizon;
        let controls: Vec<Control> = (0..h).map(|k| [0.05 * k as f64, 0.1]).collect();
        let iterate = Iterate { states: m.robot.kinematics.rollout(sc.start, &controls, m.settings.step_s), controls };
        let stage = base.stage(&iterate, m.settings.initial_trust());
        let (eval, objective, merit) = base.evaluate(&stage, &iterate.controls);
        let (eval_ext, objective_ext, merit_ext) = extended.evaluate(&stage, &iterate.controls);

        let added = 0.3 * (iterate.controls.iter().map(|u| u[0]).sum::<f64>() / h as f64);
        assert!(added > 0.0);
        assert_eq!(MeanSpeed { weight: 0.3 }.slot(), CostSlot::Other);
        assert_eq!(eval_ext, eval);
        assert_eq!(objective.other, 0.0);
        assert_eq!(objective_ext.other, added);
        assert!((objective_ext.total - objective.total - added).abs() < 1e-12);
        assert!((merit_ext - merit - added).abs() < 1e-12);
        let named_slots = ObjectiveBreakdown { total: objective.total, other: 0.0, ..objective_ext };
        assert_eq!(named_slots, objective, "the named slots do not change");
        assert!(objective.c1 != 0.0 && objective.c2 != 0.0 && objective.c3 != 0.0, "{objective:?}");
    }

    #[test]
    fn term_tables_keep_their_stamping_order() {
        use crate::planner::scheme::Scheme;
        let mut m = Scenario::load("factory").expect("the built-in scenario is valid").mission;
        let base = ["dynamics", "input_bounds", "trust_region", "safety"];
        let tail = ["tracking", "terminal", "speed", "smoothness"];
        for (scheme, collision, extra) in [
            (Scheme::PmmCommu, "point_mass", &["link_rate", "rate"][..]),
            (Scheme::Obca, "collision_dual", &[][..]),
            (Scheme::Rda, "collision_dual", &[][..]),
            (Scheme::RdaCommu, "collision_dual", &["link_rate", "rate"][..]),
            (Scheme::Cld, "collision_dual", &["link_rate", "rate", "learning"][..]),
        ] {
            m.scheme = scheme;
            let names: Vec<&str> = term_table(&m).iter().map(|t| t.name()).collect();
            let expected: Vec<&str> = base.iter().chain([&collision]).chain(&tail).chain(extra).copied().collect();
            assert_eq!(names, expected, "{scheme}");
        }
        m.scheme = Scheme::Cld;
        m.sensors.clear();
        let names: Vec<&str> = term_table(&m).iter().map(|t| t.name()).collect();
        assert!(!names.contains(&"link_rate"), "no link without sensors: {names:?}");
    }
}
