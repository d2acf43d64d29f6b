//! One MM iteration's convex program: the stage data it is built from, the variable layout,
//! and the terms that stamp their rows into a shared [`builder::ProgramBuilder`].
//!
//! The program's positions are relative to `Stage::origin` (the robot's position at step 0), so
//! that the solver sees numbers of the size of the horizon, whatever the map's extent.

pub mod builder;
pub(crate) mod terms;

use crate::model::channel::{RateSurrogate, RegionCut};
use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::model::kinematics::{position, Control, ControlLimits, Kinematics, State};
use crate::model::motion::ObstacleTrack;
use builder::{Affine, ProgramBuilder, Var};

/// A linearization point: states `0..=H` and controls `0..H`, world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Iterate {
    /// `s_0 .. s_H`.
    pub states: Vec<State>,
    /// `u_0 .. u_{H-1}`.
    pub controls: Vec<Control>,
}

/// One (obstacle, step) pair kept in the program, with the exact separating direction at the
/// iterate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionPair {
    /// Step `h` in `1..=H`.
    pub step: usize,
    /// Index into `Stage::obstacles`.
    pub obstacle: usize,
    /// `w*`: unit normal from the obstacle towards the robot at the iterate.
    pub normal: Vec2,
    /// Whether the interval from step `h - 1` to `h` is stamped too: the same separating
    /// direction certifies step `h - 1` (see `terms/collision_dual.rs`).
    pub between: bool,
}

/// The rate surrogates of one sensor along the horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorStage {
    /// Sensor position, world frame.
    pub position: Vec2,
    /// Index of the model it feeds.
    pub model: usize,
    /// Surrogate at the iterate, for steps `1..=H` (index `h - 1`).
    pub surrogates: Vec<RateSurrogate>,
    /// Region cuts of each step's surrogate (index `h - 1`).
    pub cuts: Vec<Vec<RegionCut>>,
}

/// What the learning term needs of one model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearningStage {
    /// `a_e`.
    pub a: f64,
    /// `b_e`.
    pub b: f64,
    /// Samples available before the horizon: `A_e + collected`.
    pub samples_before: f64,
    /// Samples per unit of spectral efficiency per step: `B T0 / D_e`.
    pub samples_per_rate_step: f64,
}

/// Trust-region half-widths around the iterate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrustRegion {
    /// On x and y, metres.
    pub position: f64,
    /// On theta, radians.
    pub heading: f64,
}

/// Everything the terms read to stamp one MM iteration's program.
#[derive(Debug, Clone)]
pub struct Stage {
    /// Horizon H.
    pub horizon: usize,
    /// Step T0, seconds.
    pub dt: f64,
    /// World position that the program's coordinates are relative to.
    pub origin: Vec2,
    /// Robot kinematics.
    pub kinematics: Kinematics,
    /// Control limits.
    pub limits: ControlLimits,
    /// The control applied now (the rate limit applies to `u_0 - u_prev`).
    pub u_prev: Control,
    /// The linearization point.
    pub iterate: Iterate,
    /// Reference poses for steps `1..=H` (theta unwrapped next to the iterate), world frame.
    pub reference: Vec<[f64; 3]>,
    /// Reference speeds for controls `0..H`.
    pub speeds: Vec<f64>,
    /// Trust region.
    pub trust: TrustRegion,
    /// Footprint of the robot (body frame).
    pub footprint: ConvexPolygon2,
    /// Obstacles within reach, world frame, predicted to each step (`CollisionPair::obstacle`
    /// indexes them; a pair of step `h` uses the shape at `h` and adds its planning margin to
    /// the required clearance).
    pub obstacles: Vec<ObstacleTrack>,
    /// Kept (obstacle, step) pairs.
    pub pairs: Vec<CollisionPair>,
    /// Sensors and their surrogates.
    pub sensors: Vec<SensorStage>,
    /// Models.
    pub models: Vec<LearningStage>,
    /// Scale `S2` that makes the learning term comparable to the rate term (see
    /// `terms/learning.rs`).
    pub learning_scale: f64,
    /// The clearance required and how shortfalls are charged.
    pub safety: SafetySpec,
}

/// The clearance a scheme requires, and how the program and the merit charge a shortfall.
///
/// Per step, with `c` the clearance (exact distance, or the disc gap for the point-mass model):
/// the program asks `c >= d_h + margin - zeta_h - xi_h` with `d_h` in `[required, d_max]`,
/// `0 <= zeta_h <= margin` charged `band_penalty` per metre and `xi_h >= 0` charged
/// `slack_penalty` per metre. The merit charges the same amounts at a trajectory
/// ([`SafetySpec::penalty`]), so the program is tight at its iterate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetySpec {
    /// Clearance required (d_min, OBCA's fixed distance, or PMM's disc margin), metres.
    pub required: f64,
    /// Largest safety distance `d_h` (equal to `required` when it is fixed).
    pub d_max: f64,
    /// Band above `required` kept clear when possible, so that the exact rollout of a plan whose
    /// rows are active still verifies, metres.
    pub margin: f64,
    /// Penalty per metre per step inside the band.
    pub band_penalty: f64,
    /// Penalty per metre per step below `required`.
    pub slack_penalty: f64,
}

impl SafetySpec {
    /// `band_penalty * clamp(required + margin - c, 0, margin) + slack_penalty * max(0, required - c)`.
    pub fn penalty(&self, c: f64) -> f64 {
        self.band_penalty * (self.required + self.margin - c).clamp(0.0, self.margin)
            + self.slack_penalty * (self.required - c).max(0.0)
    }

    /// The safety distance a clearance `c` keeps: `clamp(c - margin, required, d_max)`.
    pub fn kept(&self, c: f64) -> f64 {
        (c - self.margin).clamp(self.required, self.d_max)
    }
}

impl Stage {
    /// A world point in program coordinates.
    pub fn local(&self, p: Vec2) -> Vec2 {
        p - self.origin
    }
}

/// The variables every program has, and expressions that terms share.
#[derive(Debug, Clone, Default)]
pub struct Layout {
    /// `(x, y, theta)` of steps `1..=H` (index `h - 1`), program coordinates.
    pub states: Vec<[Var; 3]>,
    /// `(v, psi)` of controls `0..H`.
    pub controls: Vec<[Var; 2]>,
    /// Safety distance `d_h`, steps `1..=H`.
    pub safety: Vec<Var>,
    /// Safety slack `xi_h >= 0` below the required clearance, steps `1..=H`.
    pub slack: Vec<Var>,
    /// Band slack `0 <= zeta_h <= margin` inside the margin, steps `1..=H`.
    pub band: Vec<Var>,
    /// `Gamma~_{k,h}` as affine expressions, `[sensor][h - 1]`, once the rate link is stamped.
    pub rate: Vec<Vec<Affine>>,
    /// Stage data kept to write state expressions: `s_0` in program coordinates.
    pub s0: State,
    position_error: Vec<Option<Var>>,
    heading_error: Vec<Option<Var>>,
}

impl Layout {
    /// Creates the state, control, safety and slack variables.
    pub fn new(stage: &Stage, program: &mut ProgramBuilder) -> Self {
        let h = stage.horizon;
        let s0 = stage.iterate.states[0];
        let o = stage.origin;
        Layout {
            states: (0..h).map(|_| [program.var(), program.var(), program.var()]).collect(),
            controls: (0..h).map(|_| [program.var(), program.var()]).collect(),
            safety: (0..h).map(|_| program.var()).collect(),
            slack: (0..h).map(|_| program.var()).collect(),
            band: (0..h).map(|_| program.var()).collect(),
            rate: Vec::new(),
            s0: [s0[0] - o.x, s0[1] - o.y, s0[2]],
            position_error: vec![None; h],
            heading_error: vec![None; h],
        }
    }

    /// Component `i` of state `h` (`h = 0` is the measured state, a constant).
    pub fn state(&self, h: usize, i: usize) -> Affine {
        if h == 0 {
            Affine::constant(self.s0[i])
        } else {
            Affine::var(self.states[h - 1][i], 1.0)
        }
    }

    /// `sigma_h >= ||p_h - p*_h||^2 / 2`, created on first use and shared by all pairs of step h.
    pub fn position_error(&mut self, stage: &Stage, h: usize, program: &mut ProgramBuilder) -> Var {
        if let Some(v) = self.position_error[h - 1] {
            return v;
        }
        let sigma = program.var();
        let star = stage.local(position(&stage.iterate.states[h]));
        let dx = self.state(h, 0).plus(-star.x);
        let dy = self.state(h, 1).plus(-star.y);
        program.square_bound(&Affine::var(sigma, 2.0), &[dx, dy]);
        self.position_error[h - 1] = Some(sigma);
        sigma
    }

    /// `eps_h >= (theta_h - theta*_h)^2 / 2`, created on first use and shared by all pairs of
    /// step h.
    pub fn heading_error(&mut self, stage: &Stage, h: usize, program: &mut ProgramBuilder) -> Var {
        if let Some(v) = self.heading_error[h - 1] {
            return v;
        }
        let eps = program.var();
        let th = stage.iterate.states[h][2];
        program.square_bound(&Affine::var(eps, 2.0), &[self.state(h, 2).plus(-th)]);
        self.heading_error[h - 1] = Some(eps);
        eps
    }

    /// `-(d_h + margin) + zeta_h + xi_h`: what every collision row of step h subtracts from its
    /// clearance bound.
    pub fn safety_terms(&self, stage: &Stage, h: usize) -> Affine {
        Affine::var(self.safety[h - 1], -1.0)
            .plus(-stage.safety.margin)
            .add(self.band[h - 1], 1.0)
            .add(self.slack[h - 1], 1.0)
    }

    /// Reads the controls out of a solution.
    pub fn controls_of(&self, x: &[f64]) -> Vec<Control> {
        self.controls.iter().map(|[v, p]| [x[v.0], x[p.0]]).collect()
    }
}

/// True values at a rolled-out trajectory (world frame), for the terms' `value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// `s_0 .. s_H`.
    pub states: Vec<State>,
    /// `u_0 .. u_{H-1}`.
    pub controls: Vec<Control>,
    /// True spectral efficiency `[sensor][h - 1]`, bit/s/Hz.
    pub rates: Vec<Vec<f64>>,
    /// Exact signed clearance of steps `1..=H` to the stage's obstacles, metres.
    pub clearance: Vec<f64>,
    /// The clearance the scheme's collision model guards, per step: `clearance` for the dual
    /// models, the gap between the discs for the point-mass model.
    pub guarded: Vec<f64>,
}

/// Where a cost term's true value is reported in the planner's objective breakdown.
///
/// The six named slots are the objective's terms of the paper and the two regularisers; a new
/// cost term needs no slot of its own: [`CostSlot::Other`] counts it in the breakdown's total
/// and in its bucket of unnamed terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CostSlot {
    /// C0, path tracking.
    Tracking,
    /// C1, communication.
    Rate,
    /// C2, learning.
    Learning,
    /// C3, safety distance.
    Safety,
    /// Speed tracking.
    Speed,
    /// Control smoothness.
    Smoothness,
    /// A term without a named slot.
    Other,
}

/// One piece of the objective or one family of constraints, at one linearization.
pub trait Term {
    /// Name in reports and messages (`tracking`, `rate`, `collision_dual`, ...).
    fn name(&self) -> &'static str;
    /// Adds this term's variables, rows, cones and costs to the program.
    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder);
    /// The term's true (not surrogate), unweighted value at a trajectory; `None` for a pure
    /// constraint family.
    fn value(&self, _stage: &Stage, _eval: &Evaluation) -> Option<f64> {
        None
    }
    /// The weight its value carries in the objective.
    fn weight(&self) -> f64 {
        1.0
    }
    /// Where its value is reported in the objective breakdown ([`CostSlot::Other`] unless the
    /// term is one of the named ones).
    fn slot(&self) -> CostSlot {
        CostSlot::Other
    }
    /// Whether the stage must carry the sensors' rate surrogates (`Stage::sensors`) for this
    /// term: true for the rate link, which the rate and learning terms read.
    fn needs_surrogates(&self) -> bool {
        false
    }
}
