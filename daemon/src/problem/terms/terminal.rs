//! Terminal term, near the goal: `max(0, ||p_H - g|| - tol)^2`, the squared distance by which
//! the horizon's last position misses the goal tolerance.
//!
//! Tracking is a mean over the horizon's steps; near the goal its pull on the last position is
//! one step's share, and a plan that ends just outside the tolerance costs next to nothing more
//! than one that ends inside it (a car swinging past its goal, a robot parking short of it).
//! This term charges that miss alone. It is active only when the tracked window reaches the end
//! of its path (the last reference speed is 0, see `ReferenceWindow`): then the window's last
//! pose is the goal (or, on a detour, the end of the guide's path, which is the goal too). With
//! the plan's end inside the tolerance it is zero, and its gradient too: plans that already
//! arrive are left as they are.
//!
//! Conic form: `r >= ||p_H - g||` (second-order cone), `e >= r - tol`, `e >= 0`, cost `w e^2`.

use crate::problem::builder::{Affine, ProgramBuilder};
use crate::problem::{CostSlot, Evaluation, Layout, Stage, Term};

/// The terminal cost.
#[derive(Debug, Clone, Copy)]
pub struct Terminal {
    /// Weight (the tracking weight: it is tracking's last step, charged in full).
    pub weight: f64,
    /// The goal tolerance, metres.
    pub tolerance: f64,
}

impl Terminal {
    /// The goal, when the window reaches the end of its path.
    fn goal(stage: &Stage) -> Option<[f64; 2]> {
        let reaches_end = stage.speeds.last().is_some_and(|v| *v == 0.0);
        stage.reference.last().filter(|_| reaches_end && stage.horizon > 0).map(|r| [r[0], r[1]])
    }
}

impl Term for Terminal {
    fn name(&self) -> &'static str {
        "terminal"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        let Some(g) = Self::goal(stage) else {
            return;
        };
        if self.weight <= 0.0 {
            return;
        }
        let h = stage.horizon;
        let o = stage.origin;
        let (r, e) = (program.var(), program.var());
        program.second_order(&[
            Affine::var(r, 1.0),
            layout.state(h, 0).plus(-(g[0] - o.x)),
            layout.state(h, 1).plus(-(g[1] - o.y)),
        ]);
        program.nonneg(&Affine::var(e, 1.0).add(r, -1.0).plus(self.tolerance));
        program.nonneg(&Affine::var(e, 1.0));
        program.square_cost(&Affine::var(e, 1.0), self.weight);
    }

    fn value(&self, stage: &Stage, eval: &Evaluation) -> Option<f64> {
        let Some(g) = Self::goal(stage) else {
            return Some(0.0);
        };
        let end = eval.states.last()?;
        let miss = ((end[0] - g[0]).powi(2) + (end[1] - g[1]).powi(2)).sqrt() - self.tolerance;
        Some(miss.max(0.0).powi(2))
    }

    fn weight(&self) -> f64 {
        self.weight
    }

    fn slot(&self) -> CostSlot {
        CostSlot::Other
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics::Kinematics;
    use crate::problem::{Iterate, SafetySpec, TrustRegion};

    fn stage(speed_end: f64) -> Stage {
        let horizon = 3;
        let states = vec![[0.0, 0.0, 0.0]; horizon + 1];
        Stage {
            horizon,
            dt: 0.2,
            origin: crate::model::geometry::Vec2::new(0.0, 0.0),
            kinematics: Kinematics::Unicycle,
            limits: crate::model::kinematics::ControlLimits { min: [0.0, -1.0], max: [1.0, 1.0], rate: [1.0, 1.0] },
            u_prev: [0.0, 0.0],
            iterate: Iterate { states, controls: vec![[0.0; 2]; horizon] },
            reference: vec![[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]],
            speeds: vec![1.0, 0.5, speed_end],
            trust: TrustRegion { position: 0.3, heading: 0.2 },
            footprint: crate::model::geometry::ConvexPolygon2::rectangle(
                crate::model::geometry::Vec2::new(0.0, 0.0),
                crate::model::geometry::Vec2::new(0.6, 0.4),
                0.0,
            )
            .expect("rectangle"),
            obstacles: Vec::new(),
            pairs: Vec::new(),
            sensors: Vec::new(),
            models: Vec::new(),
            learning_scale: 1.0,
            safety: SafetySpec { required: 0.1, d_max: 0.5, margin: 0.01, band_penalty: 10.0, slack_penalty: 1e3 },
        }
    }

    fn eval_ending_at(x: f64) -> Evaluation {
        Evaluation {
            states: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [x, 0.0, 0.0]],
            controls: vec![[0.0; 2]; 3],
            rates: Vec::new(),
            clearance: Vec::new(),
            guarded: Vec::new(),
        }
    }

    #[test]
    fn charges_the_miss_beyond_the_tolerance_only_at_the_end_of_the_path() {
        let t = Terminal { weight: 1.0, tolerance: 0.3 };
        let at_end = stage(0.0);
        assert_eq!(t.value(&at_end, &eval_ending_at(2.8)), Some(0.0), "inside the tolerance");
        let v = t.value(&at_end, &eval_ending_at(2.0)).expect("a cost");
        assert!((v - 0.49).abs() < 1e-12, "(1.0 - 0.3)^2: {v}");
        assert_eq!(t.value(&stage(0.4), &eval_ending_at(2.0)), Some(0.0), "the window does not reach the end");
    }
}
