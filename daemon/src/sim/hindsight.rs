//! The hindsight check of a contact: with the movers' TRUE future, did a collision-free
//! continuation exist from the robot's states before it, and until when?
//!
//! This is the inevitable-collision-state idea turned into a test of the planner. For a run that
//! ends in a contact, the check takes the robot's recorded states from the step before the
//! contact backwards and, from each, rolls out a fixed family of continuations on the exact robot
//! model within its limits (its rate limits start from the control it was applying there),
//! checking each continuously against the world as it truly moves (`World::step`, the
//! simulator's own check). A continuation counts when it touches nothing from its start until
//! [`AFTER_CONTACT_S`] past the contact's time. The latest start from which one exists is
//! reported. A contact is *unavoidable* when no start since the mover came within
//! [`SENSING_RANGE_M`] of the robot, moving, has one (a mover that has not started yet is a
//! static obstacle to any planner); every other contact is the planner's fault.
//!
//! The family (at most 820 continuations a start): every target control of a grid (speeds
//! `v_min`, 0, `v_max / 2`, `v_max`; turns `-w_max .. w_max` in five), approached at the rate
//! limits and held; and every pair of them, the first held for 3 or 8 steps, then the second.
//! It holds braking, waiting, driving on, turning away and reversing, and their sequences (brake,
//! then go; turn away, then straighten). A search that finds nothing is a lower bound on
//! avoidability: a continuation outside the family could exist, so an "unavoidable" contact is
//! one that this family cannot avoid. The horizon is the second approximation: a continuation
//! that only postpones a contact past [`AFTER_CONTACT_S`] counts as an escape.

use serde::Serialize;

use super::closed_loop::Run;
use super::world::World;
use crate::model::geometry::{separation, Pose2};
use crate::model::kinematics::{Control, State};
use crate::scenario::Scenario;

/// How long past the contact's time a continuation must stay clear, seconds.
pub const AFTER_CONTACT_S: f64 = 5.0;
/// How near the robot's footprint a mover must have come for the robot to have sensed it,
/// metres: a 2D lidar's useful range indoors.
pub const SENSING_RANGE_M: f64 = 10.0;
/// How long the first control of a two-part continuation is held, steps.
const FIRST_PARTS: [usize; 2] = [3, 8];

/// The verdict on one contact.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hindsight {
    /// The obstacle touched (index in the scenario).
    pub obstacle: usize,
    /// Whether it moves.
    pub moving: bool,
    /// When the contact happened, seconds.
    pub contact_time_s: f64,
    /// When the obstacle first came within [`SENSING_RANGE_M`] of the robot, seconds.
    pub sensed_at_s: f64,
    /// The latest recorded state (its time, seconds) from which a collision-free continuation
    /// was found; `None` when none was, back to `sensed_at_s`.
    pub latest_escape_s: Option<f64>,
    /// Whether a continuation existed after the obstacle was sensed: the planner's fault.
    pub avoidable: bool,
    /// Continuations rolled out.
    pub continuations_tried: usize,
}

/// The hindsight check of `run`'s contact; `None` when the run has none.
pub fn check(scenario: &Scenario, run: &Run) -> Option<Hindsight> {
    let last = run.steps.last()?;
    let contact = last.contact().or_else(|| {
        (last.clearance <= 0.0).then_some(super::world::Approach {
            obstacle: usize::MAX,
            distance: last.clearance,
            time_s: last.time_s + scenario.mission.settings.step_s,
        })
    })?;
    let world = World::new(scenario);
    let moving = world.mover(contact.obstacle).is_some();
    let first = sensed_at(&world, scenario, run, contact.obstacle);
    let family = Family::new(scenario);
    let mut tried = 0;
    let mut latest = None;
    for j in (first..run.steps.len()).rev() {
        let Some(step) = run.steps.get(j) else { continue };
        let before = j.checked_sub(1).and_then(|k| run.steps.get(k)).map_or([0.0, 0.0], |s| s.control);
        let (found, n) =
            family.escape_exists(&world, step.state, before, step.time_s, contact.time_s + AFTER_CONTACT_S);
        tried += n;
        if found {
            latest = Some(step.time_s);
            break;
        }
    }
    let sensed_at_s = run.steps.get(first).map_or(0.0, |s| s.time_s);
    Some(Hindsight {
        obstacle: contact.obstacle,
        moving,
        contact_time_s: contact.time_s,
        sensed_at_s,
        latest_escape_s: latest,
        avoidable: latest.is_some(),
        continuations_tried: tried,
    })
}

/// The first step at which obstacle `i` was within [`SENSING_RANGE_M`] of the footprint and, for
/// a mover, moving (the last step when it never was before the contact; 0 for an unknown
/// obstacle). A mover that stands still before its start delay
/// is, to any planner, a static obstacle: that a person standing beside the aisle will step out is
/// not something a robot can sense, so the search starts when it does.
fn sensed_at(world: &World<'_>, scenario: &Scenario, run: &Run, i: usize) -> usize {
    let footprint = &scenario.mission.robot.footprint;
    let moving = |t: f64| {
        world.mover(i).is_none_or(|m| {
            let (v, w) = m.velocity(t);
            v.norm() > 0.0 || w != 0.0
        })
    };
    run.steps
        .iter()
        .position(|s| {
            moving(s.time_s)
                && world.obstacle_at(i, s.time_s).is_none_or(|o| {
                    separation(footprint, Pose2::new(s.state[0], s.state[1], s.state[2]), &o).distance
                        <= SENSING_RANGE_M
                })
        })
        .unwrap_or(run.steps.len().saturating_sub(1))
}

/// The continuations tried from every start (see the module documentation).
struct Family {
    targets: Vec<Control>,
    limits: crate::model::kinematics::ControlLimits,
    dt: f64,
}

impl Family {
    fn new(scenario: &Scenario) -> Self {
        let lim = scenario.mission.robot.limits;
        let mut speeds = vec![lim.min[0], 0.0f64.clamp(lim.min[0], lim.max[0]), 0.5 * lim.max[0], lim.max[0]];
        speeds.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let turns: Vec<f64> = (0..5).map(|k| lim.min[1] + (lim.max[1] - lim.min[1]) * k as f64 / 4.0).collect();
        let targets = speeds.iter().flat_map(|v| turns.iter().map(move |w| [*v, *w])).collect();
        Family { targets, limits: lim, dt: scenario.mission.settings.step_s }
    }

    /// Whether a continuation from `state` at `t` (the control applied before: `u`) stays clear
    /// until `until`; and how many were rolled out.
    fn escape_exists(&self, world: &World<'_>, state: State, u: Control, t: f64, until: f64) -> (bool, usize) {
        let steps = ((until - t) / self.dt).ceil().max(1.0) as usize;
        let mut tried = 0;
        for a in &self.targets {
            tried += 1;
            if self.clear(world, state, u, t, steps, |_| *a) {
                return (true, tried);
            }
        }
        for &k1 in &FIRST_PARTS {
            for a in &self.targets {
                for b in &self.targets {
                    tried += 1;
                    if self.clear(world, state, u, t, steps, |k| if k < k1 { *a } else { *b }) {
                        return (true, tried);
                    }
                }
            }
        }
        (false, tried)
    }

    /// Rolls out `steps` steps towards `target(k)` at the rate limits; whether none touches.
    fn clear(
        &self,
        world: &World<'_>,
        mut s: State,
        mut u: Control,
        t: f64,
        steps: usize,
        target: impl Fn(usize) -> Control,
    ) -> bool {
        let mut ledger = world.empty_ledger();
        for k in 0..steps {
            u = self.limits.step_towards(u, target(k), self.dt);
            let next = world.step(&mut ledger, &s, u, t + k as f64 * self.dt, self.dt);
            if next.collided() {
                return false;
            }
            s = next.state;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::closed_loop::{EndReason, StepRecord};

    /// A robot at (0, 0) facing +x, speed `speed`, in an open hall with one mover.
    fn hall(speed: &str, mover: &str) -> Scenario {
        let text = format!(
            "name = \"hall\"\n[robot]\nkinematics = \"unicycle\"\nfootprint = [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], \
             [-0.3, 0.2]]\nspeed = {speed}\nturn = [-1.5, 1.5]\nacceleration = 1.0\nturn_rate = 3.0\nnominal_speed = \
             0.8\n[planner]\nhorizon = 20\nstep_s = 0.2\nd_min = 0.1\nd_max = 0.5\n[mission]\nstart = [0.0, 0.0, 0.0]\n\
             goal = [20.0, 0.0]\ngoal_tolerance = 0.3\nscheme = \"cld\"\n[channel]\nnoise_dbm = -70.0\nbandwidth_hz = \
             1.0e5\nantennas = 16\n{mover}\n[[models]]\nname = \"m\"\na = 1.7\nb = 0.38\nhistorical_samples = 100\n\
             bits_per_sample = 2.0e4\n[[sensors]]\nname = \"s\"\nposition = [10.0, 8.0]\npower_w = 0.02\nmodel = \"m\"\n\
             loss = {{ beta_db = -30.0, alpha = 2.2 }}\n"
        );
        Scenario::from_toml(&text).expect("valid")
    }

    /// The robot stands still (every control 0) until something hits it.
    fn stand_until_hit(sc: &Scenario) -> Run {
        let world = World::new(sc);
        let mut ledger = world.empty_ledger();
        let dt = sc.mission.settings.step_s;
        let mut steps = Vec::new();
        for i in 0..200 {
            let t = i as f64 * dt;
            let next = world.step(&mut ledger, &sc.start, [0.0, 0.0], t, dt);
            steps.push(StepRecord {
                state: sc.start,
                control: [0.0, 0.0],
                status: crate::planner::StatusKind::Ok,
                solve_ms: 0.0,
                mm_iterations: 0,
                clearance: next.clearance,
                progress: crate::planner::progress::ProgressKind::Unknown,
                blocked_passages: 0,
                time_s: t,
                closest_static: next.closest_static,
                closest_moving: next.closest_moving,
            });
            if next.collided() {
                break;
            }
        }
        Run { steps, final_state: sc.start, ledger, end: EndReason::Collision, prediction: true, lidar: None }
    }

    /// A person walking slowly into a robot that stands in its way: the robot could have driven
    /// off at any time, the latest within a second or so of the contact.
    #[test]
    fn standing_in_the_way_of_a_slow_person_is_avoidable() {
        let sc = hall(
            "[0.0, 1.0]",
            "[[obstacles]]\nname = \"person\"\nvertices = [[-0.3, 5.7], [0.3, 5.7], [0.3, 6.3], [-0.3, 6.3]]\n\
             [obstacles.motion]\npath = [[0.0, -6.0]]\nspeed = 0.5\nmode = \"once\"\n",
        );
        let run = stand_until_hit(&sc);
        let h = check(&sc, &run).expect("a contact");
        assert!(h.moving && h.obstacle == 0);
        assert!((h.contact_time_s - 11.0).abs() < 0.3, "{h:?}");
        assert_eq!(h.sensed_at_s, 0.0);
        assert!(h.avoidable, "{h:?}");
        let latest = h.latest_escape_s.expect("an escape");
        assert!(latest > h.contact_time_s - 2.0 && latest < h.contact_time_s, "{h:?}");
    }

    /// A wall 8 m wide coming at 3 m/s from 4 m behind a robot that drives at most 1 m/s and
    /// cannot reverse: nothing the robot could do gets it out of the way.
    #[test]
    fn a_wide_fast_wall_from_close_by_is_unavoidable() {
        let sc = hall(
            "[0.0, 1.0]",
            "[[obstacles]]\nname = \"wall\"\nvertices = [[-4.5, -4.0], [-4.0, -4.0], [-4.0, 4.0], [-4.5, 4.0]]\n\
             [obstacles.motion]\ntwist = { vx = 3.0 }\n",
        );
        let run = stand_until_hit(&sc);
        let h = check(&sc, &run).expect("a contact");
        assert!(!h.avoidable, "{h:?}");
        assert_eq!(h.latest_escape_s, None);
        assert!(h.continuations_tried > 800, "every start was searched: {h:?}");
    }

    /// A person standing 0.6 m beside the robot for 5 s who then steps into it at 1.8 m/s: the
    /// robot could have driven off at any time while the person stood, but a standing person is
    /// a static obstacle to any planner; from the moment it moves there is no way out.
    #[test]
    fn a_person_who_steps_out_without_warning_is_unavoidable() {
        let sc = hall(
            "[0.0, 1.0]",
            "[[obstacles]]\nname = \"person\"\nvertices = [[-0.3, 0.8], [0.3, 0.8], [0.3, 1.4], [-0.3, 1.4]]\n\
             [obstacles.motion]\npath = [[0.0, -6.0]]\nspeed = 1.8\nmode = \"once\"\nstart_delay_s = 5.0\n",
        );
        let run = stand_until_hit(&sc);
        let h = check(&sc, &run).expect("a contact");
        assert!((h.sensed_at_s - 5.0).abs() < 1e-9, "{h:?}");
        assert!(!h.avoidable && h.latest_escape_s.is_none(), "{h:?}");
    }

    #[test]
    fn a_run_without_contact_has_no_verdict() {
        let sc = hall("[0.0, 1.0]", "");
        let mut run = stand_until_hit(&sc);
        run.end = EndReason::StepCap;
        assert!(check(&sc, &run).is_none());
    }
}
