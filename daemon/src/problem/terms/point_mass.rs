//! Point-mass collision avoidance (PMM): robot and obstacles as discs,
//! `||p_h - c_m|| - r_robot - r_m >= d_h + margin - zeta_h - xi_h` with `d_h` fixed at the
//! scheme's disc margin (`SafetySpec::required`).
//!
//! The constraint is reverse-convex; by Cauchy-Schwarz `||p - c|| >= n*^T (p - c)` for the unit
//! `n* = (p* - c) / ||p* - c||`, so the row with `n*^T (p_h - c_m)` in place of the norm is an
//! inner approximation, tight at the iterate. The pair's `normal` carries `n*`.

use crate::problem::builder::{Affine, ProgramBuilder};
use crate::problem::{Layout, Stage, Term};

/// The disc rows of every kept pair.
#[derive(Debug, Clone, Copy, Default)]
pub struct PointMass;

impl Term for PointMass {
    fn name(&self) -> &'static str {
        "point_mass"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        let r_robot = stage.footprint.radius_about(nalgebra::Vector2::zeros());
        for pair in &stage.pairs {
            let Some(track) = stage.obstacles.get(pair.obstacle) else {
                continue;
            };
            // The disc at the obstacle's predicted centre; a mover's planning margin widens it.
            let obstacle = track.at(pair.step);
            let c = obstacle.centroid();
            let extra = track.planning_margin(pair.step);
            let radii = r_robot + obstacle.radius_about(c);
            let radii = if extra != 0.0 { radii + extra } else { radii };
            let cl = stage.local(c);
            let n = pair.normal;
            let row = Affine::default()
                .add_scaled(&layout.state(pair.step, 0).plus(-cl.x), n.x)
                .add_scaled(&layout.state(pair.step, 1).plus(-cl.y), n.y)
                .plus(-radii)
                .add_scaled(&layout.safety_terms(stage, pair.step), 1.0);
            program.nonneg(&row);
        }
    }
}
