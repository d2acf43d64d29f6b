//! Dynamics: `s_{h+1} = A_h s_h + B_h u_h + c_h`, linearized at the iterate (zero cone rows).

use crate::problem::builder::ProgramBuilder;
use crate::problem::{Layout, Stage, Term};

/// The linearized kinematics as equality rows.
#[derive(Debug, Clone, Copy, Default)]
pub struct Dynamics;

impl Term for Dynamics {
    fn name(&self) -> &'static str {
        "dynamics"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        for h in 0..stage.horizon {
            let lin = stage.kinematics.linearize(stage.iterate.states[h], stage.iterate.controls[h], stage.dt);
            // The position rows of A are the identity in x, y, so the map is translation
            // invariant: the same c holds in program coordinates.
            for i in 0..3 {
                let mut e = layout.state(h + 1, i).plus(-lin.c[i]);
                for j in 0..3 {
                    if lin.a[i][j] != 0.0 {
                        e = e.add_scaled(&layout.state(h, j), -lin.a[i][j]);
                    }
                }
                for j in 0..2 {
                    if lin.b[i][j] != 0.0 {
                        e = e.add(layout.controls[h][j], -lin.b[i][j]);
                    }
                }
                program.zero(&e);
            }
        }
    }
}
