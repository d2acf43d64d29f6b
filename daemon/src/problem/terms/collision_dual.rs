//! Shape-accurate collision avoidance through the dual certificate of OBCA / RDA, convexified
//! as an inner approximation that is tight at the iterate.
//!
//! For footprint `Z` (body frame) at pose `(p, theta)` and obstacle `O`, any direction `w`
//! with `||w|| <= 1` certifies
//! `dist >= w^T p - max_{z in O} w^T z + min_{y in Z} w^T R(theta) y` (a separating direction).
//! Both extremes are over polygons, so each is attained at a vertex: `r >= w^T o` at every vertex
//! `o` of the obstacle and `s <= (R^T w)^T y` at every vertex `y` of the footprint state them
//! exactly, linear in `w`, `r`, `s`.
//!
//! OBCA and the paper write the same certificate in dual form: `lambda >= 0` over the obstacle's
//! faces with `w = H^T lambda` and `-lambda^T h` for the first extreme, `mu >= 0` over the
//! footprint's faces with `G^T mu + R^T w = 0` and `-g^T mu` for the second; by LP duality the
//! optimum is the same. The vertex form needs one variable per extreme (and `w`'s two) instead
//! of one per face, and no equalities: per pair `m_O + m_Z - 4` variables and 2 rows fewer
//! (`m` faces; 4 variables for two boxes), and every row that reads `w` reads 2 variables, not
//! `m_O`. On the factory loop: a sixth fewer nonzeros, 6-7 % less solver time, 3.3 % fewer
//! interior-point iterations, every replan with the same MM iterations (docs/replan-speed.md).
//!
//! Two parts are not jointly convex:
//!
//! - `w^T p`: for any iterate `(w*, p*)`,
//!   `w^T p = w^T p* + w*^T (p - p*) + (w - w*)^T (p - p*)
//!          >= w^T p* + w*^T (p - p*) - ||w - w*||^2 / 2 - ||p - p*||^2 / 2`;
//! - the rotation, with `delta = theta - theta*`, `R* = R(theta*)` and `R*' = R'(theta*)`:
//!   `w^T R(theta) y = (R*^T w + delta R*'^T w*)^T y
//!                   + w*^T R* ((cos delta - 1) + i (sin delta - delta)) y
//!                   + (w - w*)^T (R(theta) - R*) y`
//!   (2-D rotations as complex numbers). The first part is at least `s` whenever
//!   `s <= v^T y` at every vertex `y` of the footprint, `v = R*^T w + delta R*'^T w*`. With
//!   `|y| <= r_max` on the footprint, `|e^(i delta) - 1 - i delta| <= delta^2 / 2` bounds the
//!   second by `r_max delta^2 / 2`, and `|e^(i delta) - 1| <= |delta|` with
//!   `ab <= (a^2 + b^2) / 2` bounds the third by `r_max (||w - w*||^2 + delta^2) / 2`.
//!
//! The certificate turns with the robot to first order (a Lipschitz charge `r_max |delta|`
//! would make every turn look like lost clearance and freeze the heading near obstacles); only
//! second-order terms are charged. The row per kept (obstacle m, step h), with
//! `tau >= ||w - w*||^2 / 2`, `sigma_h >= ||p_h - p*_h||^2 / 2`, `eps_h >= delta_h^2 / 2`:
//! `w^T p* - r + w*^T (p - p*) - (1 + r_max) tau - sigma_h + s - 2 r_max eps_h
//!   >= d_h + margin - zeta_h - xi_h`.
//!
//! Each row therefore implies `dist(true footprint at (p_h, theta_h), O_m) >= d_h + margin - zeta_h - xi_h`
//! for the program's states (`dist` unsigned: zero when the shapes overlap). With `w*` the exact
//! separating normal at the iterate (from parry) the row at the iterate, with
//! `tau = sigma = eps = 0`, certifies exactly the iterate's signed distance, so MM never loses
//! feasibility; where the shapes overlap, a shorter `w` may certify slightly more than the
//! (negative) signed distance, never more than zero.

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
            let Some(track) = stage.obstacles.get(pair.obstacle) else {
                continue;
            };
            let obstacle = track.at(h);
            let extra = track.planning_margin(h);
            let s_star = stage.iterate.states[h];
            let p_star = stage.local(nalgebra::Vector2::new(s_star[0], s_star[1]));
            let (sin, cos) = s_star[2].sin_cos();
            let normal_vars = [program.var(), program.var()];
            let reach = program.var();
            let support = program.var();
            let tau = program.var();
            let sigma = layout.position_error(stage, h, program);
            let eps = layout.heading_error(stage, h, program);
            // R'(theta*)^T w*, the first-order turn of the certificate.
            let n = pair.normal;
            let turned = [-sin * n.x + cos * n.y, -cos * n.x - sin * n.y];
            let delta = layout.state(h, 2).plus(-s_star[2]);

            // `reach >= w^T o` at every vertex `o` of the obstacle (program coordinates), `r` of the
            // module documentation (which says why this and not OBCA's `lambda`).
            let w = normal_vars.map(|x| Affine::var(x, 1.0));
            for o in obstacle.vertices() {
                let o = stage.local(*o);
                program.nonneg(&Affine::var(reach, 1.0).add_scaled(&w[0], -o.x).add_scaled(&w[1], -o.y));
            }
            let mut main = Affine::default().add_scaled(&w[0], p_star.x).add_scaled(&w[1], p_star.y).add(reach, -1.0);
            // `support <= v^T y = w^T R* y + delta (R*'^T w*)^T y` at every vertex `y` of the
            // footprint (`s` of the module documentation).
            for y in fp.vertices() {
                let turned_y = turned[0] * y.x + turned[1] * y.y;
                let row = Affine::var(normal_vars[0], cos * y.x - sin * y.y)
                    .add(normal_vars[1], sin * y.x + cos * y.y)
                    .add_scaled(&delta, turned_y)
                    .add(support, -1.0);
                program.nonneg(&row);
            }
            main.push(support, 1.0);
            program.second_order(&[Affine::constant(1.0), w[0].clone(), w[1].clone()]);
            program.square_bound(
                &Affine::var(tau, 2.0),
                &[w[0].clone().plus(-pair.normal.x), w[1].clone().plus(-pair.normal.y)],
            );
            let main = main
                .add_scaled(&layout.state(h, 0).plus(-p_star.x), pair.normal.x)
                .add_scaled(&layout.state(h, 1).plus(-p_star.y), pair.normal.y)
                .add(tau, -(1.0 + r_max))
                .add(sigma, -1.0)
                .add(eps, -2.0 * r_max)
                .add_scaled(&layout.safety_terms(stage, h), 1.0);
            // A moving or uncertain obstacle asks its planning margin on top (none for a static one).
            let main = if extra != 0.0 { main.plus(-extra) } else { main };
            program.nonneg(&main);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::{distance, separation, ConvexPolygon2, Pose2, Vec2};
    use crate::model::kinematics::{ControlLimits, Kinematics};
    use crate::model::motion::ObstacleTrack;
    use crate::problem::{CollisionPair, Iterate, SafetySpec, TrustRegion};
    use clarabel::solver::{DefaultSettings, SolverStatus};

    fn footprint() -> ConvexPolygon2 {
        // The body origin off the footprint's centre, as on a robot with its rear axle as origin.
        ConvexPolygon2::rectangle(Vec2::new(0.1, 0.0), Vec2::new(0.6, 0.4), 0.0).unwrap()
    }

    /// One pair at step 1, linearized at `iterate` (world frame), program coordinates relative to
    /// `origin`.
    fn stage(iterate: [f64; 3], obstacle: &ConvexPolygon2, origin: Vec2) -> Stage {
        let fp = footprint();
        let sep = separation(&fp, Pose2::new(iterate[0], iterate[1], iterate[2]), obstacle);
        Stage {
            horizon: 1,
            dt: 0.2,
            origin,
            kinematics: Kinematics::Unicycle,
            limits: ControlLimits { min: [-1.0, -1.0], max: [1.0, 1.0], rate: [1.0, 1.0] },
            u_prev: [0.0, 0.0],
            iterate: Iterate { states: vec![iterate, iterate], controls: vec![[0.0, 0.0]] },
            reference: vec![iterate],
            speeds: vec![0.0],
            trust: TrustRegion { position: 1.0, heading: 1.0 },
            footprint: fp,
            obstacles: vec![ObstacleTrack::fixed(obstacle.clone())],
            pairs: vec![CollisionPair { step: 1, obstacle: 0, normal: sep.normal }],
            sensors: vec![],
            models: vec![],
            learning_scale: 1.0,
            safety: SafetySpec { required: 0.0, d_max: 10.0, margin: 0.0, band_penalty: 0.0, slack_penalty: 0.0 },
        }
    }

    /// The largest clearance the row certifies for the robot at `pose` (world frame),
    /// linearized at the stage's iterate: maximise `d_1` with the state fixed at `pose`, no slack.
    fn certified(stage: &Stage, pose: [f64; 3]) -> f64 {
        let mut program = ProgramBuilder::new();
        let mut layout = Layout::new(stage, &mut program);
        CollisionDual.stamp(stage, &mut layout, &mut program);
        let local = [pose[0] - stage.origin.x, pose[1] - stage.origin.y, pose[2]];
        for (i, v) in local.iter().enumerate() {
            program.zero(&Affine::var(layout.states[0][i], 1.0).plus(-v));
        }
        for v in layout.controls[0] {
            program.zero(&Affine::var(v, 1.0));
        }
        program.zero(&Affine::var(layout.slack[0], 1.0));
        program.zero(&Affine::var(layout.band[0], 1.0));
        program.linear_cost(layout.safety[0], -1.0);
        let sol = program.solve(&DefaultSettings { verbose: false, ..DefaultSettings::default() }).unwrap();
        assert_eq!(sol.status, SolverStatus::Solved, "pose {pose:?}");
        sol.x[layout.safety[0].0]
    }

    /// The exact distance (0 when the shapes overlap: the certificate bounds the unsigned
    /// distance, which is what the safety rows need).
    fn truth(pose: [f64; 3], obstacle: &ConvexPolygon2) -> f64 {
        distance(&footprint(), Pose2::new(pose[0], pose[1], pose[2]), obstacle)
    }

    struct Lcg(u64);
    impl Lcg {
        /// Uniform in [-1, 1).
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// Random scenes: an iterate at a random heading away from the program origin, a box or a
    /// triangle at 0.9-1.6 m in a random direction, apart by more than 5 cm.
    fn scenes(count: usize) -> Vec<([f64; 3], ConvexPolygon2, Vec2)> {
        let mut rng = Lcg(7);
        let mut out = Vec::new();
        while out.len() < count {
            let origin = Vec2::new(3.0 * rng.next(), 3.0 * rng.next());
            let star = [origin.x + 0.5 * rng.next(), origin.y + 0.5 * rng.next(), std::f64::consts::PI * rng.next()];
            let dir = std::f64::consts::PI * rng.next();
            let c = Vec2::new(star[0], star[1]) + (1.25 + 0.35 * rng.next()) * Vec2::new(dir.cos(), dir.sin());
            let obstacle = if rng.next() < 0.0 {
                let size = Vec2::new(0.5 + 0.3 * rng.next(), 0.5 + 0.3 * rng.next());
                ConvexPolygon2::rectangle(c, size, std::f64::consts::PI * rng.next()).unwrap()
            } else {
                let corner = |a: f64| c + 0.4 * Vec2::new(a.cos(), a.sin());
                let a = std::f64::consts::PI * rng.next();
                ConvexPolygon2::new(&[
                    corner(a),
                    corner(a + 2.0 + 0.3 * rng.next()),
                    corner(a + 4.2 + 0.3 * rng.next()),
                ])
                .unwrap()
            };
            if truth(star, &obstacle) > 0.05 {
                out.push((star, obstacle, origin));
            }
        }
        out
    }

    #[test]
    fn the_row_never_certifies_more_clearance_than_the_true_shapes_have() {
        let mut rng = Lcg(11);
        let mut checked = 0;
        for (star, obstacle, origin) in scenes(40) {
            let stage = stage(star, &obstacle, origin);
            let mut poses: Vec<[f64; 3]> = (0..8)
                .map(|_| [star[0] + 0.3 * rng.next(), star[1] + 0.3 * rng.next(), star[2] + 0.5 * rng.next()])
                .collect();
            // Pure turns, where only the rotation terms act.
            poses.extend([-0.5, -0.2, 0.2, 0.5].map(|d| [star[0], star[1], star[2] + d]));
            for pose in poses {
                let (c, t) = (certified(&stage, pose), truth(pose, &obstacle));
                assert!(c <= t + 1e-6, "certified {c} > true {t} at {pose:?} (iterate {star:?}, {obstacle:?})");
                checked += 1;
            }
        }
        // A configuration (found in review) where the first-order turn alone, without the
        // second-order charges, certifies 1.19983 m against a true 1.19957 m.
        let obstacle = ConvexPolygon2::new(&[
            Vec2::new(0.943, 1.038),
            Vec2::new(1.434, 1.719),
            Vec2::new(1.298, 1.817),
            Vec2::new(0.807, 1.136),
        ])
        .unwrap();
        let pose = [0.0359, -0.0367, 2.4854];
        let (c, t) = (certified(&stage([0.0, 0.0, 2.5547], &obstacle, Vec2::zeros()), pose), truth(pose, &obstacle));
        assert!(c <= t + 1e-6, "certified {c} > true {t}");
        assert_eq!(checked, 40 * 12);
    }

    #[test]
    fn the_row_is_tight_at_the_iterate_and_first_order_accurate_in_the_heading() {
        let r_max = footprint().radius_about(Vec2::zeros());
        for (star, obstacle, origin) in scenes(40) {
            let stage = stage(star, &obstacle, origin);
            let at = certified(&stage, star);
            assert!((at - truth(star, &obstacle)).abs() < 1e-5, "not tight at {star:?}: {at}");
            // The certificate turns with the robot: what it loses against the truth on a pure
            // turn is second order (measured: at most 2.4 r_max delta^2 over these scenes, the
            // same at 0.02 and 0.05 rad); a first-order term of the wrong size, or a Lipschitz
            // charge r_max |delta|, loses in proportion to delta.
            for d in [-0.05, -0.02, 0.02, 0.05] {
                let pose = [star[0], star[1], star[2] + d];
                let loss = truth(pose, &obstacle) - certified(&stage, pose);
                assert!(loss <= 3.0 * r_max * d * d + 1e-6, "turn {d} at {star:?}: loses {loss}");
            }
        }
    }
}
