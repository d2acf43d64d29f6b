//! The progress monitor: whether the robot is getting anywhere, judged from its measured states
//! over a sliding window (`stall_window_s`), and why not when it is not.
//!
//! Each replan records one sample of the measured state: its progress along the reference (the
//! reference window's projection), its distance to the goal, and the guide's collision-free
//! distance still to go (to the next waypoint round the static obstacles, plus the reference
//! beyond it; the measure the seeds are compared by). Over the window, the robot *advances*
//! when any of them improved by at least [`stall_threshold_m`]: a robot going around an
//! obstacle away from a straight reference still closes on the goal, a robot following a
//! winding reference still moves along it, and a robot on a detour round a block, driving away
//! from both the reference and the goal, still shortens its route. Otherwise, and short of the
//! goal tolerance, it has stopped, and the monitor names why:
//!
//! - **waiting** for a moving obstacle near it (within `d_max`, the robot's radius and what the
//!   nominal speed covers in one window): a robot that lets a mover pass is not stuck, the
//!   plan's status is left as it is;
//! - **stalled, goal unreachable**: a car whose speed range has no reverse, with the goal inside
//!   one of its two smallest turning circles, cannot reach it by driving forward from here;
//! - **stalled, blocked** by the nearest obstacle when it is within `d_max` (where the safety
//!   rows and the safety term act), named by its index in the snapshot, with the clearance;
//! - **stalled, no descent** otherwise: free space ahead, and MM stationary where it stands.
//!
//! Until the samples cover a whole window the monitor says nothing (`Unknown`). Samples are
//! kept at least half a step apart, so a robot publishing at 50 Hz keeps as few as one at
//! 5 Hz; a clock that runs backwards or jumps by more than the window starts the log afresh.
//! The log is part of the warm start and of its recorded state, so replay re-judges exactly.

use serde::{Deserialize, Serialize};

use super::mission::Mission;
use super::Snapshot;
use crate::model::geometry::{separation, ConvexPolygon2, Pose2, Vec2};
use crate::model::kinematics::{position, Kinematics, State};
use crate::model::motion::motion_of;

/// Share of the distance the nominal speed covers in one window that counts as progress.
pub const STALL_PROGRESS_FRACTION: f64 = 0.05;
/// Smallest progress over the window that counts, metres (the resolution of a robot's
/// localisation, above it).
pub const MIN_STALL_PROGRESS_M: f64 = 0.05;

/// The progress over one window below which a robot has stopped, metres:
/// `max(MIN_STALL_PROGRESS_M, STALL_PROGRESS_FRACTION v_nom window)` (0.12 m for the built-in
/// robot and the default window of 3 s).
pub fn stall_threshold_m(mission: &Mission) -> f64 {
    let window = mission.settings.stall_window_s;
    MIN_STALL_PROGRESS_M.max(STALL_PROGRESS_FRACTION * mission.robot.nominal_speed.abs() * window)
}

/// One recorded sample of the measured state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ProgressSample {
    /// The state's time, seconds.
    pub time_s: f64,
    /// Progress along the reference, metres.
    pub along_m: f64,
    /// Distance to the goal, metres.
    pub to_goal_m: f64,
    /// The guide's collision-free distance still to go, metres (`None`: no guide, or a sample
    /// recorded before this measure existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub route_to_go_m: Option<f64>,
}

impl ProgressSample {
    /// The sample of the snapshot's state: its time, `along_m` along the reference, its distance
    /// to the goal and the guide's `route_to_go_m`.
    pub(crate) fn of(snap: &Snapshot<'_>, along_m: f64, route_to_go_m: Option<f64>) -> Self {
        let to_goal_m = (position(&snap.state.pose) - snap.mission.goal()).norm();
        Self { time_s: snap.state.time_s, along_m, to_goal_m, route_to_go_m }
    }

    /// How much `self` improved on `earlier` by the best of the three measures, metres.
    pub fn gained_since(&self, earlier: &ProgressSample) -> f64 {
        let route = match (earlier.route_to_go_m, self.route_to_go_m) {
            (Some(then), Some(now)) if then.is_finite() && now.is_finite() => then - now,
            _ => f64::NEG_INFINITY,
        };
        (self.along_m - earlier.along_m).max(earlier.to_goal_m - self.to_goal_m).max(route)
    }
}

/// How much farther than it can drive a robot may seem to move between two states before the
/// progress monitor takes it as moved (put back, relocalised), metres: well above a
/// localisation's correction, well below a lap.
pub const MOVED_M: f64 = 0.5;

/// Whether the robot is getting anywhere (see the module documentation). Carried in the plan's
/// diagnostics and, as a progress code, on the wire (`service::wire` converts it).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "state", rename_all = "snake_case")]
pub enum Progress {
    /// Not judged: the samples do not cover a window yet, or the replan refused its input.
    #[default]
    Unknown,
    /// Progress over the window.
    Advancing,
    /// Stopped while a moving obstacle is near: waiting for it, not stuck.
    Waiting {
        /// The moving obstacle's index in the snapshot.
        obstacle: usize,
    },
    /// Stopped short of the goal, with no mover to wait for.
    Stalled {
        /// Why.
        cause: StallCause,
    },
    /// Within the goal tolerance.
    AtGoal,
}

/// Why a robot has stopped short of its goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StallCause {
    /// The nearest obstacle is within `d_max`.
    Blocked {
        /// Its index in the snapshot.
        obstacle: usize,
        /// The footprint's exact clearance to it, metres.
        clearance_m: f64,
    },
    /// The guide found no route to the next waypoint through gaps of at least the robot's width
    /// plus `2 d_min`.
    NoRoute,
    /// Free space ahead and the cost stationary where the robot stands.
    NoDescent,
    /// The robot has waited for a moving obstacle longer than `planner.max_wait_s`.
    WaitedTooLong {
        /// The mover it waits for (index in the snapshot).
        obstacle: usize,
        /// How long it has waited, seconds.
        waited_s: f64,
    },
    /// The goal lies inside a turning circle of a robot that cannot reverse.
    GoalUnreachable {
        /// Distance to the goal, metres.
        distance_m: f64,
        /// The smallest turning radius, metres.
        turning_radius_m: f64,
    },
}

impl std::fmt::Display for StallCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StallCause::Blocked { obstacle, clearance_m } => {
                write!(f, "blocked by obstacle {obstacle} at clearance {clearance_m:.2} m")
            }
            StallCause::NoRoute => f.write_str("no route through gaps of robot width + 2 d_min to the next waypoint"),
            StallCause::NoDescent => f.write_str("no descent: cost stationary with free space ahead"),
            StallCause::WaitedTooLong { obstacle, waited_s } => {
                write!(f, "waited {waited_s:.1} s for moving obstacle {obstacle}, longer than planner.max_wait_s")
            }
            StallCause::GoalUnreachable { distance_m, turning_radius_m } => write!(
                f,
                "goal not reachable with these kinematics from here: {distance_m:.2} m away, inside the \
                 {turning_radius_m:.2} m turning circle, no reverse"
            ),
        }
    }
}

/// A progress state without its details: what reports count and compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ProgressKind {
    /// [`Progress::Unknown`].
    Unknown,
    /// [`Progress::Advancing`].
    Advancing,
    /// [`Progress::Waiting`].
    Waiting,
    /// [`Progress::Stalled`].
    Stalled,
    /// [`Progress::AtGoal`].
    AtGoal,
}

impl ProgressKind {
    /// Lowercase name, as reports and the wire's code names spell it.
    pub fn name(self) -> &'static str {
        match self {
            ProgressKind::Unknown => "unknown",
            ProgressKind::Advancing => "advancing",
            ProgressKind::Waiting => "waiting",
            ProgressKind::Stalled => "stalled",
            ProgressKind::AtGoal => "at_goal",
        }
    }
}

impl Progress {
    /// The state without its details.
    pub fn kind(&self) -> ProgressKind {
        match self {
            Progress::Unknown => ProgressKind::Unknown,
            Progress::Advancing => ProgressKind::Advancing,
            Progress::Waiting { .. } => ProgressKind::Waiting,
            Progress::Stalled { .. } => ProgressKind::Stalled,
            Progress::AtGoal => ProgressKind::AtGoal,
        }
    }

    /// Whether the robot stood still short of the goal with nothing to wait for.
    pub fn is_stalled(&self) -> bool {
        matches!(self, Progress::Stalled { .. })
    }
}

/// What the monitor judges from besides the samples: the measured state's progress along the
/// reference, the guide's distance to go, and whether the guide found a route.
pub(crate) struct Judged {
    /// Progress along the reference now, metres.
    pub(crate) along_m: f64,
    /// The guide's collision-free distance to go from the robot, metres (`None`: no guide).
    pub(crate) route_to_go_m: Option<f64>,
    /// Whether the guide found a route to its next waypoint.
    pub(crate) routed: bool,
}

/// The samples over the last window (and the newest one before it, the window's anchor).
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Monitor {
    samples: Vec<ProgressSample>,
    /// Since when the robot has been waiting for movers (the anchor of its first `Waiting`
    /// judgement), seconds; `None` while it is not waiting.
    waiting_since_s: Option<f64>,
}

impl Monitor {
    /// A monitor with recorded samples.
    pub(crate) fn from_samples(samples: &[ProgressSample], waiting_since_s: Option<f64>) -> Self {
        Self { samples: samples.to_vec(), waiting_since_s }
    }

    /// Since when the robot has been waiting for movers, if it is.
    pub(crate) fn waiting_since_s(&self) -> Option<f64> {
        self.waiting_since_s
    }

    /// The recorded samples, oldest first.
    pub(crate) fn samples(&self) -> &[ProgressSample] {
        &self.samples
    }

    /// How long the robot has gained less than `threshold` (along the reference and towards the
    /// goal) up to `now`, by the recorded samples: zero when the newest sample is already that
    /// far behind, the whole log's span when no sample is.
    pub(crate) fn still_for(&self, now: &ProgressSample, threshold: f64) -> f64 {
        let moved = |s: &&ProgressSample| now.gained_since(s) >= threshold;
        let since = self.samples.iter().rev().find(moved).or(self.samples.first());
        since.map_or(0.0, |s| (now.time_s - s.time_s).max(0.0))
    }

    /// Moves every sample's route still to go by `offset` metres: the guide's route changed by
    /// that much where the robot stands (a passage closed, `planner::blocked_passages`), and
    /// the window goes on, measured by the new route. A non-finite offset drops the measure
    /// from the samples.
    pub(crate) fn rebase_route(&mut self, offset: f64) {
        for s in &mut self.samples {
            s.route_to_go_m = s.route_to_go_m.map(|r| r + offset).filter(|r| offset.is_finite() && r.is_finite());
        }
    }

    /// What `now` gained on the newest sample at least `span` seconds older (the monitor's
    /// judgement over a window of `span`); `None` when no sample is that old.
    pub(crate) fn gained_over(&self, now: &ProgressSample, span: f64) -> Option<f64> {
        let cutoff = now.time_s - span + 1e-9;
        self.samples.iter().rev().find(|s| s.time_s <= cutoff).map(|s| now.gained_since(s))
    }

    /// Records the snapshot's state and judges its progress; a wait for movers longer than
    /// `planner.max_wait_s` is a stall ([`StallCause::WaitedTooLong`]).
    pub(crate) fn judge(&mut self, snap: &Snapshot<'_>, judged: &Judged) -> Progress {
        let progress = self.judge_motion(snap, judged);
        let Progress::Waiting { obstacle } = progress else {
            self.waiting_since_s = None;
            return progress;
        };
        let anchor = self.samples.first().map_or(snap.state.time_s, |s| s.time_s);
        let since = *self.waiting_since_s.get_or_insert(anchor);
        let waited_s = snap.state.time_s - since;
        if waited_s > snap.mission.settings.max_wait_s {
            return Progress::Stalled { cause: StallCause::WaitedTooLong { obstacle, waited_s } };
        }
        progress
    }

    /// The judgement of the robot's motion over the window (waits not capped).
    fn judge_motion(&mut self, snap: &Snapshot<'_>, judged: &Judged) -> Progress {
        let m = snap.mission;
        let now = ProgressSample::of(snap, judged.along_m, judged.route_to_go_m);
        let top_speed = m.robot.limits.max[0].abs().max(m.robot.limits.min[0].abs());
        let anchor = self.record(now, m.settings.stall_window_s, m.settings.step_s, top_speed);
        if now.to_goal_m <= m.goal_tolerance {
            return Progress::AtGoal;
        }
        let Some(anchor) = anchor else {
            return Progress::Unknown;
        };
        if now.gained_since(&anchor) >= stall_threshold_m(m) {
            return Progress::Advancing;
        }
        if let Some(obstacle) = nearby_mover(snap) {
            return Progress::Waiting { obstacle };
        }
        Progress::Stalled { cause: cause(snap, judged, now.to_goal_m) }
    }

    /// Adds `now` (unless the newest sample is less than half a step old), drops what lies
    /// before the window's anchor, and returns the anchor: the newest sample at least a window
    /// old.
    ///
    /// The log starts anew when time runs backwards or skips more than a window, and when the
    /// robot was moved: its distance to the goal changed by more than it can drive at
    /// `top_speed` in the time since the newest sample, plus [`MOVED_M`]. A robot put back at the
    /// start (the demo's next lap), relocalised or carried has not stalled over the window
    /// before; until a window of the new samples says so it is not judged (issue 23: 148
    /// `Stalled` plans a lap at 50 Hz).
    fn record(&mut self, now: ProgressSample, window: f64, step: f64, top_speed: f64) -> Option<ProgressSample> {
        if let Some(last) = self.samples.last() {
            let dt = now.time_s - last.time_s;
            let moved = (now.to_goal_m - last.to_goal_m).abs() > top_speed * dt.max(0.0) + MOVED_M;
            if !(0.0..=window + step).contains(&dt) || !dt.is_finite() || moved {
                self.samples.clear();
            }
        }
        let spaced = self.samples.last().is_none_or(|last| now.time_s - last.time_s >= 0.5 * step);
        let cutoff = now.time_s - window + 1e-9;
        let anchor = self.samples.iter().rposition(|s| s.time_s <= cutoff);
        if let Some(k) = anchor {
            self.samples.drain(..k);
        }
        let anchor = anchor.and_then(|_| self.samples.first().copied());
        if spaced {
            self.samples.push(now);
        }
        anchor
    }
}

/// The nearest moving obstacle within `d_max + radius + v_nom window` of the footprint, if any.
pub(crate) fn nearby_mover(snap: &Snapshot<'_>) -> Option<usize> {
    let m = snap.mission;
    let near = m.settings.d_max + m.robot.radius() + m.robot.nominal_speed.abs() * m.settings.stall_window_s;
    nearest(snap, near, |i| motion_of(snap.motions, i).moves()).map(|(i, _)| i)
}

/// The obstacle nearest to the footprint among those `keep` admits and within `within` metres,
/// with its clearance. Obstacles whose bounding circle is farther are passed over without an
/// exact query.
fn nearest(snap: &Snapshot<'_>, within: f64, keep: impl Fn(usize) -> bool) -> Option<(usize, f64)> {
    let s = snap.state.pose;
    let pose = Pose2::new(s[0], s[1], s[2]);
    let robot = &snap.mission.robot;
    let (here, body) = (Vec2::new(s[0], s[1]), robot.radius());
    let close = |o: &ConvexPolygon2| {
        let c = o.centroid();
        // A NaN bound keeps the obstacle: the exact query decides.
        ((c - here).norm() - o.radius_about(c) - body).partial_cmp(&within) != Some(std::cmp::Ordering::Greater)
    };
    snap.obstacles
        .iter()
        .enumerate()
        .filter(|(i, o)| keep(*i) && close(o))
        .map(|(i, o)| (i, separation(&robot.footprint, pose, o).distance))
        .filter(|(_, c)| c.is_finite() && *c <= within)
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// Why a robot that stopped short of the goal (with no mover near) is stalled.
fn cause(snap: &Snapshot<'_>, judged: &Judged, to_goal_m: f64) -> StallCause {
    let m = snap.mission;
    if let Some(turning_radius_m) = goal_in_turning_circle(snap) {
        return StallCause::GoalUnreachable { distance_m: to_goal_m, turning_radius_m };
    }
    if let Some((obstacle, clearance_m)) = nearest(snap, m.settings.d_max, |_| true) {
        return StallCause::Blocked { obstacle, clearance_m };
    }
    if !judged.routed {
        return StallCause::NoRoute;
    }
    StallCause::NoDescent
}

/// For a car that cannot reverse: its smallest turning radius when the goal lies inside one of
/// the two circles of that radius tangent to its heading at its position (no forward path of
/// bounded curvature reaches a point inside them without leaving and coming back).
fn goal_in_turning_circle(snap: &Snapshot<'_>) -> Option<f64> {
    if snap.mission.robot.limits.min[0] < 0.0 {
        return None;
    }
    goal_inside_turning_circle(snap.mission, snap.state.pose).map(|(radius, _)| radius)
}

/// For a car (any speed range): its smallest turning radius and the side of the circle (`1`
/// left, `-1` right) when the goal lies inside one of the two circles of that radius tangent to
/// its heading at `s`, by more than the goal tolerance.
pub(crate) fn goal_inside_turning_circle(m: &Mission, s: State) -> Option<(f64, f64)> {
    let Kinematics::Ackermann { wheelbase } = m.robot.kinematics else {
        return None;
    };
    let steer = m.robot.limits.max[1].abs().min(m.robot.limits.min[1].abs());
    if steer <= 1e-6 {
        return None;
    }
    let radius = wheelbase / steer.tan();
    let (p, normal) = (position(&s), Vec2::new(-s[2].sin(), s[2].cos()));
    let goal = m.goal();
    // The goal tolerance lets a path end that far from the goal.
    [1.0, -1.0]
        .into_iter()
        .find(|side| (goal - (p + normal * (side * radius))).norm() < radius - m.goal_tolerance)
        .map(|side| (radius, side))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn judge_at(monitor: &mut Monitor, sc: &Scenario, x: f64, t: f64) -> Progress {
        let ledger = sc.mission.empty_ledger();
        let mut state = sc.start_state();
        state.pose[0] = x;
        state.time_s = t;
        let snap = Snapshot::new(state, &sc.obstacles, &sc.mission, &ledger);
        monitor.judge(&snap, &Judged { along_m: x - sc.start[0], route_to_go_m: None, routed: true })
    }

    #[test]
    fn a_robot_that_stops_in_front_of_a_box_is_stalled_after_one_window() {
        let sc = Scenario::load("factory").expect("built in");
        let mut monitor = Monitor::default();
        // Drives at 0.5 m/s for 4 s, then stands 0.11 m in front of the crate (x = 3.4 - 0.3 - 0.11).
        let stop = 2.99;
        let mut first_stalled = None;
        for k in 0..60 {
            let t = k as f64 * 0.2;
            let x = (1.0 + 0.5 * t).min(stop);
            let p = judge_at(&mut monitor, &sc, x, t);
            if k < 15 {
                assert_eq!(p, Progress::Unknown, "step {k}: window not covered yet");
            }
            if (15..20).contains(&k) {
                assert_eq!(p, Progress::Advancing, "step {k}");
            }
            if p.is_stalled() && first_stalled.is_none() {
                first_stalled = Some(t);
                match p {
                    Progress::Stalled { cause: StallCause::Blocked { obstacle: 0, clearance_m } } => {
                        assert!((clearance_m - 0.11).abs() < 1e-6, "{clearance_m}")
                    }
                    other => panic!("blocked by the crate expected: {other:?}"),
                }
            }
        }
        // The robot stopped at t = 3.98 s; the window is 3 s; the threshold 0.12 m is covered
        // at 0.5 m/s in 0.24 s: stalled from about 3.98 + 3 - 0.24.
        let t = first_stalled.expect("stalled");
        assert!((6.4..=7.0).contains(&t), "first stalled at {t}");
        assert!(monitor.samples().len() <= 17, "bounded: {}", monitor.samples().len());
    }

    #[test]
    fn a_stop_far_from_obstacles_is_no_descent_and_a_moving_neighbour_is_waiting() {
        let mut sc = Scenario::load("factory").expect("built in");
        sc.obstacles.truncate(1);
        let mut monitor = Monitor::default();
        let mut last = Progress::Unknown;
        for k in 0..20 {
            last = judge_at(&mut monitor, &sc, 2.0, k as f64 * 0.2);
        }
        assert_eq!(last, Progress::Stalled { cause: StallCause::NoDescent });
        let motions = [crate::model::motion::ObstacleMotion { velocity: Vec2::new(0.0, 0.5), ..Default::default() }];
        let ledger = sc.mission.empty_ledger();
        let mut state = sc.start_state();
        state.pose[0] = 2.0;
        state.time_s = 4.0;
        let snap = Snapshot::new(state, &sc.obstacles, &sc.mission, &ledger).with_motions(&motions, 4.0);
        let p = monitor.judge(&snap, &Judged { along_m: 1.0, route_to_go_m: None, routed: true });
        assert_eq!(p, Progress::Waiting { obstacle: 0 });
    }

    /// Waiting beside a mover is waiting until `max_wait_s`, then a stall that names the mover;
    /// the wait survives a round trip through the recorded warm state, and ends when the robot
    /// moves on.
    #[test]
    fn a_wait_longer_than_the_cap_is_a_stall() {
        let mut sc = Scenario::load("factory").expect("built in");
        sc.obstacles.truncate(1);
        sc.mission.settings.max_wait_s = 8.0;
        let motions = [crate::model::motion::ObstacleMotion { velocity: Vec2::new(0.0, 0.5), ..Default::default() }];
        let ledger = sc.mission.empty_ledger();
        let judge = |monitor: &mut Monitor, x: f64, t: f64| {
            let mut state = sc.start_state();
            state.pose[0] = x;
            state.time_s = t;
            let snap = Snapshot::new(state, &sc.obstacles, &sc.mission, &ledger).with_motions(&motions, t);
            monitor.judge(&snap, &Judged { along_m: x - sc.start[0], route_to_go_m: None, routed: true })
        };
        let mut monitor = Monitor::default();
        let mut verdicts = Vec::new();
        for k in 0..=60 {
            let t = k as f64 * 0.2;
            verdicts.push((t, judge(&mut monitor, 2.0, t)));
            monitor = Monitor::from_samples(monitor.samples(), monitor.waiting_since_s());
        }
        let first_wait = verdicts.iter().find(|(_, p)| p.kind() == ProgressKind::Waiting).map(|v| v.0);
        assert_eq!(first_wait, Some(3.0), "waiting once a window shows no progress");
        let stalled = verdicts.iter().find(|(_, p)| p.is_stalled()).expect("a stall");
        assert!((stalled.0 - 8.2).abs() < 1e-9, "8 s after the anchor at 0: {stalled:?}");
        let Progress::Stalled { cause: StallCause::WaitedTooLong { obstacle, waited_s } } = &stalled.1 else {
            panic!("{stalled:?}")
        };
        assert_eq!(*obstacle, 0);
        assert!(*waited_s > 8.0);
        assert!(verdicts.iter().filter(|(t, _)| *t > 8.1).all(|(_, p)| p.is_stalled()));
        // Driving on ends the wait: advancing, and the next wait starts from nothing.
        let driving: Vec<Progress> =
            (1..=20).map(|k| judge(&mut monitor, 2.0 + 0.2 * k as f64, 12.0 + 0.2 * k as f64)).collect();
        assert_eq!(driving.last(), Some(&Progress::Advancing), "{driving:?}");
        assert_eq!(monitor.waiting_since_s(), None);
    }

    #[test]
    fn a_car_beside_its_goal_that_cannot_reverse_is_told_so() {
        let path = format!("{}/../docs/experiments/stall-car.toml", env!("CARGO_MANIFEST_DIR"));
        let mut sc = Scenario::load(&path).expect("the car scene");
        sc.obstacles.clear();
        // Standing at (20, 5) heading east; the goal 2 m ahead and 2 m to the left, inside the
        // left turning circle (radius 3 / tan 0.5 = 5.49 m, centre (20, 10.49)).
        let goal = Vec2::new(22.0, 7.0);
        if let Some(last) = sc.mission.reference.last_mut() {
            *last = goal;
        }
        let run = |sc: &Scenario| {
            let mut monitor = Monitor::default();
            let ledger = sc.mission.empty_ledger();
            let mut last = Progress::Unknown;
            for k in 0..20 {
                let mut state = sc.start_state();
                state.pose = [20.0, 5.0, 0.0];
                state.time_s = k as f64 * 0.2;
                let snap = Snapshot::new(state, &sc.obstacles, &sc.mission, &ledger);
                last = monitor.judge(&snap, &Judged { along_m: 19.0, route_to_go_m: None, routed: true });
            }
            last
        };
        match run(&sc) {
            Progress::Stalled { cause: StallCause::GoalUnreachable { distance_m, turning_radius_m } } => {
                assert!((distance_m - 8f64.sqrt()).abs() < 1e-9, "{distance_m}");
                assert!((turning_radius_m - 3.0 / 0.5f64.tan()).abs() < 1e-9, "{turning_radius_m}");
            }
            other => panic!("goal unreachable expected: {other:?}"),
        }
        sc.mission.robot.limits.min[0] = -1.0;
        assert_eq!(run(&sc), Progress::Stalled { cause: StallCause::NoDescent }, "a car that can reverse");
    }

    #[test]
    fn a_clock_jump_restarts_the_window_and_the_goal_ends_it() {
        let sc = Scenario::load("factory").expect("built in");
        let mut monitor = Monitor::default();
        for k in 0..20 {
            judge_at(&mut monitor, &sc, 2.0, k as f64 * 0.2);
        }
        assert_eq!(judge_at(&mut monitor, &sc, 2.0, 100.0), Progress::Unknown);
        assert_eq!(judge_at(&mut monitor, &sc, 1.0, 50.0), Progress::Unknown, "backwards");
        assert_eq!(judge_at(&mut monitor, &sc, 18.9, 50.2), Progress::AtGoal);
    }

    /// A robot driving a detour away from the reference and the goal (both measures worse every
    /// step) while its route to go shrinks is advancing; the same drive without the route
    /// measure was judged stalled.
    #[test]
    fn a_detour_that_shortens_the_route_is_progress() {
        let sc = Scenario::load("factory").expect("built in");
        let ledger = sc.mission.empty_ledger();
        let judge = |monitor: &mut Monitor, k: usize, route: Option<f64>| {
            let mut state = sc.start_state();
            let t = k as f64 * 0.2;
            // Backs off along -x at 0.4 m/s: further from the goal, behind on the reference.
            state.pose[0] = 3.0 - 0.4 * t;
            state.time_s = t;
            let snap = Snapshot::new(state, &sc.obstacles, &sc.mission, &ledger);
            let along_m = state.pose[0] - sc.start[0];
            monitor.judge(&snap, &Judged { along_m, route_to_go_m: route.map(|r| r - 0.4 * t), routed: true })
        };
        let (mut with_route, mut without) = (Monitor::default(), Monitor::default());
        for k in 0..25 {
            let (a, b) = (judge(&mut with_route, k, Some(30.0)), judge(&mut without, k, None));
            if k >= 16 {
                assert_eq!(a, Progress::Advancing, "step {k}: the route shrinks");
                assert!(b.is_stalled(), "step {k}: without the route {b:?}");
            }
        }
    }

    /// A route that changes under the robot (a passage closed) is measured anew: rebased by the
    /// change, a sample that stood on the old route is neither progress nor loss on the new one;
    /// a non-finite change drops the route measure.
    #[test]
    fn a_rebased_route_measures_the_samples_by_the_new_route() {
        let sample =
            |t: f64, route: f64| ProgressSample { time_s: t, along_m: 1.0, to_goal_m: 8.0, route_to_go_m: Some(route) };
        let mut monitor = Monitor::from_samples(&[sample(0.0, 9.0), sample(1.0, 9.0)], None);
        // The robot turned back: behind on the reference, farther from the goal.
        let now = ProgressSample { along_m: 0.5, to_goal_m: 8.5, ..sample(2.8, 14.0) };
        assert_eq!(monitor.gained_over(&now, 2.8), Some(-0.5), "the longer route looks like a loss");
        monitor.rebase_route(5.0);
        assert_eq!(monitor.gained_over(&now, 2.8), Some(0.0));
        assert_eq!(monitor.gained_over(&now, 3.0), None, "no sample is 3 s old");
        monitor.rebase_route(f64::INFINITY);
        assert!(monitor.samples().iter().all(|s| s.route_to_go_m.is_none()));
    }
}
