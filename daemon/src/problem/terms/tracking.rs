//! C0, path tracking: `(1/H) sum_{h=1..H} (x_h - x^r_h)^2 + (y_h - y^r_h)^2 + w_theta (theta_h - theta^r_h)^2`.

use crate::model::kinematics::angle_diff;
use crate::problem::builder::ProgramBuilder;
use crate::problem::{CostSlot, Evaluation, Layout, Stage, Term};

/// The tracking cost.
#[derive(Debug, Clone, Copy)]
pub struct Tracking {
    /// alpha0.
    pub weight: f64,
    /// `w_theta`, per rad^2.
    pub heading: f64,
}

impl Term for Tracking {
    fn name(&self) -> &'static str {
        "tracking"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        let k = self.weight / stage.horizon as f64;
        for h in 1..=stage.horizon {
            let r = stage.reference[h - 1];
            let o = stage.origin;
            program.square_cost(&layout.state(h, 0).plus(-(r[0] - o.x)), k);
            program.square_cost(&layout.state(h, 1).plus(-(r[1] - o.y)), k);
            program.square_cost(&layout.state(h, 2).plus(-r[2]), k * self.heading);
        }
    }

    fn value(&self, stage: &Stage, eval: &Evaluation) -> Option<f64> {
        let total: f64 = (1..=stage.horizon)
            .map(|h| {
                let (s, r) = (eval.states[h], stage.reference[h - 1]);
                (s[0] - r[0]).powi(2) + (s[1] - r[1]).powi(2) + self.heading * angle_diff(s[2], r[2]).powi(2)
            })
            .sum();
        Some(total / stage.horizon as f64)
    }

    fn weight(&self) -> f64 {
        self.weight
    }
    fn slot(&self) -> CostSlot {
        CostSlot::Tracking
    }
}
