//! The simulated world of a scenario, in one place for the closed-loop simulator and the demo's
//! robot: the exact robot model stepped over a control held for `dt`, the data credited on the
//! world's TRUE channel (the scenario's `truth_sensors`: the planner's model unless the
//! scenario's `[truth]` overrides it), the obstacles where their scripts put them at any
//! simulated time (`scenario::mover`), what perception reports about the movers (their current
//! velocity, with the scenario's noise), the exact clearance of the footprint (parry) at the
//! poses and continuously between them (`continuous.rs`), and the goal.
//!
//! The planner never sees this channel: it plans with `mission.sensors`. Crediting data here and
//! nowhere else keeps the simulator and the demo reporting the same world.

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

use super::continuous::{closest_over_step, RobotSweep};
use crate::model::geometry::{separation, ConvexPolygon2, Pose2};
use crate::model::kinematics::{position, Control, State};
use crate::model::learning::{credit_step, DataLedger};
use crate::model::motion::{ObstacleMotion, MAX_OBSTACLE_SPEED};
use crate::scenario::mover::Mover;
use crate::scenario::Scenario;

/// The simulated world of one scenario (borrowed; the world has no state of its own: the robot's
/// state and the ledger belong to the caller, and every obstacle's pose is a function of time).
#[derive(Debug, Clone, Copy)]
pub struct World<'a> {
    scenario: &'a Scenario,
}

/// The closest the robot came to one obstacle over a step.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Approach {
    /// Index of the obstacle in the scenario.
    pub obstacle: usize,
    /// Smallest exact distance over the step, metres (negative: penetration depth).
    pub distance: f64,
    /// Simulated time at which it was found, seconds.
    pub time_s: f64,
}

/// The deeper of two closest approaches when it is a contact (distance at most 0).
pub fn deepest_contact(a: Option<Approach>, b: Option<Approach>) -> Option<Approach> {
    [a, b].into_iter().flatten().filter(|a| a.distance <= 0.0).min_by(|a, b| a.distance.total_cmp(&b.distance))
}

/// The outcome of one step of the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The state after the step (exact robot model).
    pub state: State,
    /// Exact clearance of the footprint at that state to the nearest obstacle where it is at the
    /// end of the step, metres (infinite without obstacles).
    pub clearance: f64,
    /// The closest approach to a static obstacle over the whole step (continuous check).
    pub closest_static: Option<Approach>,
    /// The closest approach to a moving obstacle over the whole step (continuous check).
    pub closest_moving: Option<Approach>,
}

impl Step {
    /// Whether the footprint touched an obstacle at the end pose or anywhere in between.
    pub fn collided(&self) -> bool {
        self.clearance <= 0.0 || self.contact().is_some()
    }

    /// The deepest contact of the step found by the continuous check, if any.
    pub fn contact(&self) -> Option<Approach> {
        deepest_contact(self.closest_static, self.closest_moving)
    }
}

impl<'a> World<'a> {
    /// The world of `scenario`.
    pub fn new(scenario: &'a Scenario) -> Self {
        Self { scenario }
    }

    /// An empty ledger sized for the scenario's sensors and models.
    pub fn empty_ledger(&self) -> DataLedger {
        let m = &self.scenario.mission;
        m.empty_ledger()
    }

    /// Distance from the state's position to the goal, metres.
    pub fn distance_to_goal(&self, state: &State) -> f64 {
        (position(state) - self.scenario.mission.goal()).norm()
    }

    /// Whether the state is within the scenario's goal tolerance.
    pub fn at_goal(&self, state: &State) -> bool {
        self.distance_to_goal(state) <= self.scenario.mission.goal_tolerance
    }

    /// The script of obstacle `i`, if it moves.
    pub fn mover(&self, i: usize) -> Option<&'a Mover> {
        self.scenario.movers.get(i).and_then(Option::as_ref)
    }

    /// Whether any obstacle of the scenario moves.
    pub fn has_movers(&self) -> bool {
        self.scenario.movers.iter().any(Option::is_some)
    }

    /// Obstacle `i` where it is at simulated time `t`.
    pub fn obstacle_at(&self, i: usize, t: f64) -> Option<ConvexPolygon2> {
        let shape = self.scenario.obstacles.get(i)?;
        Some(self.mover(i).map_or_else(|| shape.clone(), |m| m.shape_at(shape, t)))
    }

    /// Every obstacle where it is at simulated time `t`.
    pub fn obstacles_at(&self, t: f64) -> Vec<ConvexPolygon2> {
        (0..self.scenario.obstacles.len()).filter_map(|i| self.obstacle_at(i, t)).collect()
    }

    /// What perception reports at time `t` about each obstacle (empty in a static world): a
    /// mover's current velocity and yaw rate plus its scenario's noise, and its growth.
    pub fn reported_motions(&self, t: f64) -> Vec<ObstacleMotion> {
        if !self.has_movers() {
            return Vec::new();
        }
        (0..self.scenario.obstacles.len())
            .map(|i| match self.mover(i) {
                None => ObstacleMotion::STATIC,
                Some(m) => with_noise(m.reported(t), m.velocity_noise, noise_seed(self.scenario.seed, i, t)),
            })
            .collect()
    }

    /// Exact clearance of the footprint at `state` to the nearest obstacle where it is at time
    /// `t`, metres.
    pub fn clearance(&self, state: &State, t: f64) -> f64 {
        let footprint = &self.scenario.mission.robot.footprint;
        let pose = Pose2::new(state[0], state[1], state[2]);
        self.obstacles_at(t).iter().map(|o| separation(footprint, pose, o).distance).fold(f64::INFINITY, f64::min)
    }

    /// Credits the data received while driving from `from` to `to` in `dt` seconds, on the
    /// world's true channel.
    pub fn credit(&self, ledger: &mut DataLedger, from: &State, to: &State, dt: f64) {
        let m = &self.scenario.mission;
        credit_step(ledger, &self.scenario.truth_sensors, &m.models, &m.link, position(from), position(to), dt);
    }

    /// One step from simulated time `t`: `control` held for `dt` on the exact robot model from
    /// `state`, the data of the step credited into `ledger` (true channel), the exact clearance
    /// after it, and the closest approaches over the step (continuous check against the
    /// obstacles as they move).
    pub fn step(&self, ledger: &mut DataLedger, state: &State, control: Control, t: f64, dt: f64) -> Step {
        let robot = &self.scenario.mission.robot;
        let next = robot.kinematics.step(*state, control, dt);
        self.credit(ledger, state, &next, dt);
        let sweep =
            RobotSweep { kinematics: robot.kinematics, footprint: &robot.footprint, state: *state, control, dt };
        let (mut closest_static, mut closest_moving): (Option<Approach>, Option<Approach>) = (None, None);
        for (i, shape) in self.scenario.obstacles.iter().enumerate() {
            let (c, slot) = match self.mover(i) {
                None => (closest_over_step(&sweep, |_| shape.clone(), 0.0), &mut closest_static),
                Some(m) => (
                    closest_over_step(&sweep, |tau| m.shape_at(shape, t + tau), m.point_speed_bound(shape)),
                    &mut closest_moving,
                ),
            };
            if slot.is_none_or(|a| c.distance < a.distance) {
                *slot = Some(Approach { obstacle: i, distance: c.distance, time_s: t + c.at_s });
            }
        }
        Step { state: next, clearance: self.clearance(&next, t + dt), closest_static, closest_moving }
    }
}

/// The seed of the noise on obstacle `i`'s report at time `t`: the scenario's seed, the
/// obstacle and the millisecond of the report, so that a run's noise does not depend on what
/// else was drawn before (the same at every scheme, and in the demo at any rate).
fn noise_seed(seed: u64, i: usize, t: f64) -> u64 {
    let ms = (t * 1e3).round().max(0.0) as u64;
    seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ ms.wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
}

/// A draw of the standard normal distribution (Box-Muller; `1 - u` keeps the logarithm's
/// argument in (0, 1]).
pub(crate) fn standard_normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let (u1, u2) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `motion` with Gaussian noise of standard deviation `sigma` on each velocity component, its
/// speed capped at the wire's [`MAX_OBSTACLE_SPEED`] (the report stays valid).
fn with_noise(motion: ObstacleMotion, sigma: f64, seed: u64) -> ObstacleMotion {
    if sigma <= 0.0 {
        return motion;
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut normal = || standard_normal(&mut rng);
    let mut velocity = motion.velocity + crate::model::geometry::Vec2::new(sigma * normal(), sigma * normal());
    let speed = velocity.norm();
    if speed > MAX_OBSTACLE_SPEED {
        velocity *= MAX_OBSTACLE_SPEED / speed;
    }
    ObstacleMotion { velocity, ..motion }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn factory_with(truth: &str) -> Scenario {
        let (_, text) = crate::scenario::BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("built in");
        Scenario::from_toml(&format!("{text}\n{truth}\n")).expect("valid scenario")
    }

    #[test]
    fn a_truth_override_changes_the_credited_data_of_a_step() {
        let model = factory_with("");
        let truth =
            factory_with("[[truth.sensors]]\nname = \"s2\"\nloss = { beta_db = -36.0, alpha = 2.2 }\nregions = []\n");
        let (a, b) = (World::new(&model), World::new(&truth));
        let (mut la, mut lb) = (a.empty_ledger(), b.empty_ledger());
        let start = model.start;
        let sa = a.step(&mut la, &start, [0.8, 0.0], 0.0, 0.2);
        let sb = b.step(&mut lb, &start, [0.8, 0.0], 0.0, 0.2);
        assert_eq!(sa, sb, "the robot and the obstacles are the same world");
        assert_eq!(la.bits_per_sensor[0], lb.bits_per_sensor[0], "s1 is not overridden");
        assert!(la.bits_per_sensor[1] > 0.0);
        assert!(
            lb.bits_per_sensor[1] < la.bits_per_sensor[1],
            "a 6 dB weaker true channel delivers less: {} vs {}",
            lb.bits_per_sensor[1],
            la.bits_per_sensor[1]
        );
        // The planner's model is not the world's: crediting on it gives the model's figure.
        let mut planner_view = b.empty_ledger();
        let m = &truth.mission;
        credit_step(&mut planner_view, &m.sensors, &m.models, &m.link, position(&start), position(&sb.state), 0.2);
        assert_eq!(planner_view, la);
    }

    #[test]
    fn goal_and_clearance() {
        let sc = factory_with("");
        let w = World::new(&sc);
        assert!(!w.at_goal(&sc.start));
        let goal = sc.mission.goal();
        assert!(w.at_goal(&[goal.x, goal.y, 0.0]));
        assert!(w.clearance(&sc.start, 0.0) > 0.0);
        let crate_centre = [4.0, 5.2, 0.0];
        let s = Step {
            state: crate_centre,
            clearance: w.clearance(&crate_centre, 0.0),
            closest_static: None,
            closest_moving: None,
        };
        assert!(s.collided());
    }

    /// The factory with one more obstacle `name`, the box `vertices`, moving per `motion`.
    fn factory_with_mover(vertices: &str, motion: &str) -> Scenario {
        let (_, text) = crate::scenario::BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("built in");
        let cut = text.find("[[models]]").expect("models");
        let mover = format!("[[obstacles]]\nname = \"m\"\nvertices = {vertices}\n[obstacles.motion]\n{motion}\n\n");
        Scenario::from_toml(&format!("{}{mover}{}", &text[..cut], &text[cut..])).expect("valid scenario")
    }

    #[test]
    fn the_world_moves_a_twist_and_a_path_exactly() {
        let sc = factory_with_mover(
            "[[2.8, 7.8], [3.2, 7.8], [3.2, 8.2], [2.8, 8.2]]",
            "twist = { vx = 0.5, vy = -0.25 }\nstart_delay_s = 1.0",
        );
        let w = World::new(&sc);
        let at = |t: f64| w.obstacle_at(8, t).expect("obstacle 8").centroid();
        assert!((at(0.5) - crate::model::geometry::Vec2::new(3.0, 8.0)).norm() < 1e-12, "waiting");
        assert!((at(5.0) - crate::model::geometry::Vec2::new(5.0, 7.0)).norm() < 1e-12, "4 s of (0.5, -0.25)");
        for (moved, fixed) in w.obstacles_at(3.0).iter().zip(&sc.obstacles[..8]) {
            assert_eq!(moved.vertices(), fixed.vertices(), "the static obstacles stay");
        }
        let motions = w.reported_motions(3.0);
        assert_eq!(motions.len(), 9);
        assert!(motions[..8].iter().all(ObstacleMotion::is_static));
        assert_eq!(motions[8].velocity, crate::model::geometry::Vec2::new(0.5, -0.25));
        let sc =
            factory_with_mover("[[2.8, 7.8], [3.2, 7.8], [3.2, 8.2], [2.8, 8.2]]", "path = [[6.0, 8.0]]\nspeed = 1.5");
        let w = World::new(&sc);
        let at = |t: f64| w.obstacle_at(8, t).expect("obstacle 8").centroid();
        // 3 m out at 1.5 m/s (2 s), then back: at 3 s half way back.
        assert!((at(1.0) - crate::model::geometry::Vec2::new(4.5, 8.0)).norm() < 1e-12);
        assert!((at(3.0) - crate::model::geometry::Vec2::new(4.5, 8.0)).norm() < 1e-12);
        let v = w.reported_motions(3.0)[8].velocity;
        assert!((v - crate::model::geometry::Vec2::new(-1.5, 0.0)).norm() < 1e-12, "{v:?}");
        assert!(World::new(&factory_with("")).reported_motions(3.0).is_empty(), "a static world reports nothing");
    }

    #[test]
    fn the_velocity_noise_is_seeded_and_of_its_size() {
        let sc = factory_with_mover(
            "[[2.8, 7.8], [3.2, 7.8], [3.2, 8.2], [2.8, 8.2]]",
            "twist = { vx = 1.0 }\nvelocity_noise = 0.2",
        );
        let w = World::new(&sc);
        let errors: Vec<f64> = (0..2000).map(|k| w.reported_motions(k as f64 * 0.2)[8].velocity.x - 1.0).collect();
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / errors.len() as f64).sqrt();
        assert!(mean.abs() < 0.02 && (sd - 0.2).abs() < 0.02, "mean {mean}, sd {sd}");
        assert_eq!(w.reported_motions(7.4), w.reported_motions(7.4), "the same report for the same time");
        let mut other = sc.clone();
        other.seed = 99;
        assert_ne!(World::new(&other).reported_motions(7.4)[8], w.reported_motions(7.4)[8], "the seed counts");
    }

    /// A bar crossing the robot's spot at 12 m/s: clear at both poses of the step, through the
    /// robot in between. Only the continuous check sees it.
    #[test]
    fn a_collision_between_the_poses_is_a_collision() {
        let sc = factory_with_mover("[[0.5, 3.7], [2.0, 3.7], [2.0, 3.9], [0.5, 3.9]]", "twist = { vy = 12.0 }");
        let w = World::new(&sc);
        let mut ledger = w.empty_ledger();
        let step = w.step(&mut ledger, &sc.start, [0.0, 0.0], 0.0, 0.2);
        assert!(step.clearance > 0.5, "clear at the end pose: {}", step.clearance);
        assert!(w.clearance(&sc.start, 0.0) > 0.5, "and at the start");
        let contact = step.contact().expect("a contact between the poses");
        assert_eq!(contact.obstacle, 8);
        assert!(contact.time_s > 0.05 && contact.time_s < 0.15, "{contact:?}");
        assert!(step.collided() && step.closest_moving == Some(contact));
        assert!(step.closest_static.is_some_and(|a| a.distance > 0.1), "{:?}", step.closest_static);
    }
}
