//! Shape-accurate collision avoidance through the dual certificate of OBCA / RDA, convexified
//! as an inner approximation that is tight at the iterate.
//!
//! For footprint `Z = {z : G z <= g}` at pose `(p, theta)` and obstacle `O = {z : H z <= h}`,
//! any `lambda, mu >= 0` with `G^T mu + R(theta)^T H^T lambda = 0` and `||H^T lambda|| <= 1`
//! certify `dist >= lambda^T (H p - h) - g^T mu` (weak duality). Two parts are bilinear:
//!
//! - `w^T p` with `w = H^T lambda`: for any iterate `(w*, p*)`,
//!   `w^T p = w^T p* + w*^T (p - p*) + (w - w*)^T (p - p*)
//!          >= w^T p* + w*^T (p - p*) - ||w - w*||^2 / 2 - ||p - p*||^2 / 2`,
//!   a concave lower bound, so the row below is convex (two second-order cones);
//! - the rotation: the equality is written at `theta*`, which certifies the distance of the
//!   footprint turned to `theta*`; turning to `theta` moves a body point by at most
//!   `r_max |theta - theta*|` (`r_max` the footprint's largest vertex norm), charged to the row.
//!
//! The row per kept (obstacle m, step h):
//! `lambda^T (H p* - h) + w*^T (p - p*) - tau - sigma_h - g^T mu - r_max e_h >= d_h + margin - zeta_h - xi_h`,
//! `2 tau >= ||H^T lambda - w*||^2`, `2 sigma_h >= ||p_h - p*_h||^2`, `e_h >= |theta_h - theta*_h|`.
//!
//! Each row therefore implies `dist(true footprint at (p_h, theta_h), O_m) >= d_h + margin - zeta_h - xi_h`
//! for the program's states; with `w*` the exact separating normal at the iterate (from parry)
//! the iterate itself satisfies the row with `tau = sigma = e = 0`, so MM never loses feasibility.

use crate::problem::builder::{Affine, ProgramBuilder};
use crate::problem::{Layout, Stage, Term};

/// The dual collision rows of every kept pair.
#[derive(Debug, Clone, Copy, Default)]
pub struct CollisionDual;

impl Term for CollisionDual {
    fn name(&self) -> &'static str {
        "collision_dual"
    }

    fn stamp(&self, stage: &Stage, layout: &mut Layout, program: &mut ProgramBuilder) {
        let fp = &stage.footprint;
        let r_max = fp.radius_about(nalgebra::Vector2::zeros());
        for pair in &stage.pairs {
            let h = pair.step;
            let obstacle = &stage.obstacles[pair.obstacle];
            let s_star = stage.iterate.states[h];
            let p_star = stage.local(nalgebra::Vector2::new(s_star[0], s_star[1]));
            let (sin, cos) = s_star[2].sin_cos();
            let lambdas: Vec<_> = obstacle.normals().iter().map(|_| program.var()).collect();
            let mus: Vec<_> = fp.normals().iter().map(|_| program.var()).collect();
            let tau = program.var();
            let sigma = layout.position_error(stage, h, program);
            let e = layout.heading_error(stage, h, program);

            let mut w = [Affine::default(), Affine::default()];
            let mut rotated = [Affine::default(), Affine::default()];
            let mut main = Affine::default();
            for ((l, n), off) in lambdas.iter().zip(obstacle.normals()).zip(obstacle.offsets()) {
                program.nonneg(&Affine::var(*l, 1.0));
                w[0].push(*l, n.x);
                w[1].push(*l, n.y);
                rotated[0].push(*l, cos * n.x + sin * n.y);
                rotated[1].push(*l, -sin * n.x + cos * n.y);
                let local_offset = off - n.dot(&stage.origin);
                main.push(*l, n.dot(&p_star) - local_offset);
            }
            for ((m, gn), goff) in mus.iter().zip(fp.normals()).zip(fp.offsets()) {
                program.nonneg(&Affine::var(*m, 1.0));
                rotated[0].push(*m, gn.x);
                rotated[1].push(*m, gn.y);
                main.push(*m, -goff);
            }
            program.zero(&rotated[0]);
            program.zero(&rotated[1]);
            program.second_order(&[Affine::constant(1.0), w[0].clone(), w[1].clone()]);
            program.square_bound(
                &Affine::var(tau, 2.0),
                &[w[0].clone().plus(-pair.normal.x), w[1].clone().plus(-pair.normal.y)],
            );
            let main = main
                .add_scaled(&layout.state(h, 0).plus(-p_star.x), pair.normal.x)
                .add_scaled(&layout.state(h, 1).plus(-p_star.y), pair.normal.y)
                .add(tau, -1.0)
                .add(sigma, -1.0)
                .add(e, -r_max)
                .add_scaled(&layout.safety_terms(stage, h), 1.0);
            program.nonneg(&main);
        }
    }
}
