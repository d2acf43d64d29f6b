//! The simulated world of a scenario, in one place for the closed-loop simulator and the demo's
//! robot: the exact robot model stepped over a control held for `dt`, the data credited on the
//! world's TRUE channel (the scenario's `truth_sensors`: the planner's model unless the
//! scenario's `[truth]` overrides it), the exact clearance of the footprint (parry), and the goal.
//!
//! The planner never sees this channel: it plans with `mission.sensors`. Crediting data here and
//! nowhere else keeps the simulator and the demo reporting the same world.

use crate::model::geometry::{separation, Pose2};
use crate::model::kinematics::{position, Control, State};
use crate::model::learning::{credit_step, DataLedger};
use crate::scenario::Scenario;

/// The simulated world of one scenario (borrowed; the world has no state of its own: the robot's
/// state and the ledger belong to the caller).
#[derive(Debug, Clone, Copy)]
pub struct World<'a> {
    scenario: &'a Scenario,
}

/// The outcome of one step of the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The state after the step (exact robot model).
    pub state: State,
    /// Exact clearance of the footprint at that state to the nearest obstacle, metres
    /// (infinite without obstacles).
    pub clearance: f64,
}

impl Step {
    /// Whether the footprint touches an obstacle (exact clearance `<= 0`).
    pub fn collided(&self) -> bool {
        self.clearance <= 0.0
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

    /// Exact clearance of the footprint at `state` to the nearest obstacle, metres.
    pub fn clearance(&self, state: &State) -> f64 {
        let footprint = &self.scenario.mission.robot.footprint;
        let pose = Pose2::new(state[0], state[1], state[2]);
        self.scenario.obstacles.iter().map(|o| separation(footprint, pose, o).distance).fold(f64::INFINITY, f64::min)
    }

    /// Credits the data received while driving from `from` to `to` in `dt` seconds, on the
    /// world's true channel.
    pub fn credit(&self, ledger: &mut DataLedger, from: &State, to: &State, dt: f64) {
        let m = &self.scenario.mission;
        credit_step(ledger, &self.scenario.truth_sensors, &m.models, &m.link, position(from), position(to), dt);
    }

    /// One step: `control` held for `dt` on the exact robot model from `state`, the data of the
    /// step credited into `ledger` (true channel), and the exact clearance after it.
    pub fn step(&self, ledger: &mut DataLedger, state: &State, control: Control, dt: f64) -> Step {
        let next = self.scenario.mission.robot.kinematics.step(*state, control, dt);
        self.credit(ledger, state, &next, dt);
        Step { state: next, clearance: self.clearance(&next) }
    }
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
        let sa = a.step(&mut la, &start, [0.8, 0.0], 0.2);
        let sb = b.step(&mut lb, &start, [0.8, 0.0], 0.2);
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
        assert!(w.clearance(&sc.start) > 0.0);
        let crate_centre = [4.0, 5.2, 0.0];
        let s = Step { state: crate_centre, clearance: w.clearance(&crate_centre) };
        assert!(s.collided());
    }
}
