//! The bridge's loop: ROS inputs to the daemon, the daemon's plans to ROS outputs.
//!
//! One thread does it all, so that the daemon's client (one per robot) needs no lock: it takes
//! the waiting ROS messages (`intake.rs`) and the daemon's newest plan, sends what is due, and
//! waits (`wake.rs`) until a ROS message or a plan comes or the next command is due. A state goes to the daemon with the first
//! odometry after each replan period, stamped with the odometry's stamp; cmd_vel goes out at
//! its rate and at once on every new plan. No state is sent before a route is in force
//! (`routes.rs`): the daemon's scenario has a reference of its own, and the robot must not drive
//! it. A plan is driven only when it answers a state sent for the route in force, from the
//! daemon instance the route was given to.

mod intake;
mod routes;
mod wake;

use std::collections::VecDeque;
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use cldnav_client::{Client, ReceiveError};
use cldnav_perception::{Perception, PerceptionSettings};
use ros2_client::ParameterValue;
use tracing::{info, warn};

use crate::command::{command, Clock, Command, HeldPlan};
use crate::diagnostics::{diagnostics, Counters};
use crate::follow_path::{FollowLink, Outcome};
use crate::latency::{AddedLatency, Part, Timeline};
use crate::local_plan::local_plan;
use crate::markers::{markers, Scene};
use crate::msg::geometry_msgs::{Twist, TwistStamped};
use crate::msg::nav2_msgs::FollowPathResult;
use crate::msg::std_msgs::Header;
use crate::obstacle_set::Shapes;
use crate::odometry::PoseHistory;
use crate::ros_ports::{CmdVel, Ports};
use crate::settings::Settings;

/// The longest wait of the loop: parameter changes and FollowPath requests come on channels
/// that cannot wake it.
const MAX_WAIT: Duration = Duration::from_millis(10);
/// A refusal of the same input kind is logged at most this often.
const LOG_EVERY: Duration = Duration::from_secs(5);

/// Why the bridge stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The daemon's client failed while waiting for a plan.
    #[error("the daemon's plan channel failed")]
    Receive(#[source] ReceiveError),
}

/// The route in force: the configuration version the daemon gave it and the daemon instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Route {
    version: u64,
    epoch: u64,
}

/// A state sent to the daemon.
#[derive(Debug, Clone, Copy)]
struct SentState {
    seq: u64,
    stamp_ns: u64,
    /// When its odometry reached the DDS reader.
    arrived: Instant,
    /// When it was sent.
    at: Instant,
}

/// A dynamic obstacle source: its newest shapes and their stamp.
#[derive(Debug, Clone, Default)]
struct Source {
    shapes: Shapes,
    stamp_ns: Option<u64>,
}

/// The bridge between one ROS node and one daemon.
pub struct Bridge {
    s: Settings,
    ports: Ports,
    client: Client,
    perception: Perception,
    map: Shapes,
    tracked: Source,
    seen: Source,
    sent_set: Shapes,
    poses: PoseHistory,
    odom_at: Option<Instant>,
    route: Option<Route>,
    /// The states sent, newest last.
    sent: VecDeque<SentState>,
    plan: Option<HeldPlan>,
    /// The newest plan's way here, until its first cmd_vel is sent.
    unsent_plan: Option<Timeline>,
    latency: AddedLatency,
    stalled_since: Option<Instant>,
    next_replan: Instant,
    next_cmd: Instant,
    next_diag: Instant,
    set_sent_at: Option<Instant>,
    counters: Counters,
    logged: Vec<(&'static str, Instant)>,
    params: Receiver<(String, ParameterValue)>,
    follow: FollowLink,
    pending: Option<routes::PendingRoute>,
    wake: wake::Wake,
    /// Last, so that it is dropped after the topics and the action it made (fields drop in
    /// order; DDS logs an error for each endpoint left behind by a participant gone first).
    _node: ros2_client::Node,
}

/// What the bridge is made of (built by `node.rs`).
pub struct Parts {
    /// Settings.
    pub settings: Settings,
    /// The ROS node (kept: dropping it stops its spinner).
    pub node: ros2_client::Node,
    /// The node's topics.
    pub ports: Ports,
    /// The daemon's client.
    pub client: Client,
    /// The known map.
    pub map: Vec<Vec<[f64; 2]>>,
    /// Parameter changes the parameter services accepted.
    pub params: Receiver<(String, ParameterValue)>,
    /// The FollowPath action's link.
    pub follow: FollowLink,
}

impl Bridge {
    /// A bridge of `parts`; refused when perception's settings are out of range or the map is
    /// not one perception can use.
    pub fn new(parts: Parts) -> Result<Self, crate::node::StartError> {
        let Parts { settings, node, mut ports, client, map, params, follow } = parts;
        let wake = wake::Wake::new(&mut ports, &client).map_err(crate::node::StartError::Wait)?;
        let known = cldnav_perception::StaticMap::new(&map).map_err(crate::node::StartError::Map)?;
        let ps = PerceptionSettings { range_sigma: settings.range_sigma, ..PerceptionSettings::default() };
        let perception = Perception::new(ps).map_err(crate::node::StartError::Perception)?.with_map(known);
        let now = Instant::now();
        Ok(Self {
            s: settings,
            _node: node,
            ports,
            client,
            perception,
            map: Shapes::still(map),
            tracked: Source::default(),
            seen: Source::default(),
            sent_set: Shapes::default(),
            poses: PoseHistory::default(),
            odom_at: None,
            route: None,
            sent: VecDeque::new(),
            plan: None,
            unsent_plan: None,
            latency: AddedLatency::default(),
            stalled_since: None,
            next_replan: now,
            next_cmd: now,
            next_diag: now,
            set_sent_at: None,
            counters: Counters::default(),
            logged: Vec::new(),
            params,
            follow,
            pending: None,
            wake,
        })
    }

    /// Runs until SIGINT or SIGTERM, then sends zero cmd_vel.
    pub fn run(&mut self) -> Result<(), RunError> {
        self.apply_scheme();
        loop {
            // iceoryx2's handler records SIGINT and SIGTERM; its first call installs it.
            if self.client.node().wait(Duration::ZERO).is_err() {
                break;
            }
            self.take_inputs();
            match self.client.next_plan(Duration::ZERO) {
                Ok(Some(plan)) => self.take_plan(&plan),
                Ok(None) => {}
                Err(ReceiveError::Interrupted) => break,
                Err(e) => {
                    self.send_cmd(&Command::hold("bridge stopped"));
                    return Err(RunError::Receive(e));
                }
            }
            self.tick();
            let due = self.next_cmd.min(self.next_diag).saturating_duration_since(Instant::now());
            self.wake.wait(due.min(MAX_WAIT));
        }
        self.send_cmd(&Command::hold("bridge stopped"));
        let q = |part, q| self.latency.quantile(part, q).map_or("-".to_string(), |v| format!("{v:.0}"));
        let c = &self.counters;
        info!(
            plans = c.plans,
            states = c.states,
            scans = c.scans,
            refused = c.refused_inputs,
            "stopping: zero cmd_vel sent; added latency (odometry to cmd_vel less the solve) p50 {} us, p99 {} us, \
             max {} us over {} plans; p50 of its parts: odometry to state {} us, daemon less solve {} us, plan to \
             cmd_vel {} us",
            q(Part::Total, 0.5),
            q(Part::Total, 0.99),
            q(Part::Total, 1.0),
            self.latency.len(),
            q(Part::ToState, 0.5),
            q(Part::Daemon, 0.5),
            q(Part::ToCommand, 0.5),
        );
        Ok(())
    }

    fn refused(&mut self, kind: &'static str, why: String) {
        self.counters.refused_inputs += 1;
        self.counters.last_refusal = why.clone();
        self.warn_limited(kind, &why);
    }

    /// Logs `why` about input `kind` as a warning, at most once every [`LOG_EVERY`] per kind.
    fn warn_limited(&mut self, kind: &'static str, why: &str) {
        let now = Instant::now();
        let due = match self.logged.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, at)) if now.duration_since(*at) < LOG_EVERY => false,
            Some((_, at)) => {
                *at = now;
                true
            }
            None => {
                self.logged.push((kind, now));
                true
            }
        };
        if due {
            warn!(input = kind, "{why}");
        }
    }

    /// Drives `plan` if it answers a state of the route in force; a plan of another daemon
    /// instance ends the route (the daemon restarted and lost it).
    fn take_plan(&mut self, plan: &cldnav_client::PlanView) {
        let Some(route) = self.route else { return };
        if plan.epoch != route.epoch {
            self.drop_route("the daemon restarted: the route was lost; send it again");
            return;
        }
        let taken = Instant::now();
        let Some(state) = self.sent.iter().find(|s| s.seq == plan.state_sequence).copied() else { return };
        if plan.config_version < route.version || plan.state_epoch != self.client.epoch() {
            return;
        }
        let (arrived, state_sent, solve_us) = (state.arrived, state.at, plan.solve_us);
        self.unsent_plan = Some(Timeline { arrived, state_sent, plan_taken: taken, solve_us });
        self.on_plan(HeldPlan::new(plan, state.stamp_ns, taken));
    }

    /// Drives `plan` at once, then publishes what shows it (the local plan and the markers).
    fn on_plan(&mut self, plan: HeldPlan) {
        self.counters.plans += 1;
        let stalled = plan.status == Some(cldnav_schema::PlanStatusCode::Stalled);
        self.stalled_since = if stalled { self.stalled_since.or(Some(plan.received)) } else { None };
        self.plan = Some(plan);
        self.send_command();
        let Some(plan) = &self.plan else { return };
        let header = Header::at(plan.answered_ns, &self.s.frame_id);
        let _ = self.ports.local_plan.publish(local_plan(
            &plan.states,
            plan.answered_ns,
            self.s.plan_step_s,
            &self.s.frame_id,
        ));
        let scene = Scene {
            header,
            states: &plan.states,
            footprint: &self.s.footprint,
            obstacles: &self.sent_set,
            step_s: self.s.plan_step_s,
        };
        let _ = self.ports.markers.publish(markers(&scene));
    }

    /// Ends the route in force: the robot is held, a FollowPath goal ends with `why`.
    fn drop_route(&mut self, why: &str) {
        if self.route.take().is_some() {
            warn!("{why}");
        }
        self.plan = None;
        self.follow.end_active(Outcome::aborted(FollowPathResult::NO_VALID_CONTROL, why.into()));
    }

    fn current_command(&self) -> Command {
        if self.route.is_none() {
            return Command::hold(crate::diagnostics::IDLE);
        }
        let now = Instant::now();
        if let Some(why) = self.silent_sensor() {
            return Command::hold(why);
        }
        let clock = Clock {
            now_ns: cldnav_schema::now_ns(),
            now,
            odom_age: self.odom_at.map(|t| now.saturating_duration_since(t)),
            stalled_since: self.stalled_since,
        };
        command(self.plan.as_ref(), clock, &self.s)
    }

    /// Sends the command valid now, and the next one at the command rate from now.
    fn send_command(&mut self) {
        self.next_cmd = Instant::now() + Duration::from_secs_f64(1.0 / self.s.cmd_rate_hz);
        let cmd = self.current_command();
        self.send_cmd(&cmd);
        if let Some(timeline) = self.unsent_plan.take() {
            self.latency.record(timeline, Instant::now());
        }
        if self.follow.update(self.poses.newest().copied(), self.plan.as_ref(), &cmd, self.s.abort_after_s) {
            // The goal ended: its route is no longer followed.
            self.route = None;
            self.plan = None;
        }
    }

    fn tick(&mut self) {
        let now = Instant::now();
        if now >= self.next_cmd {
            self.send_command();
        }
        if now >= self.next_diag {
            self.next_diag = now + Duration::from_secs(1);
            let cmd = self.current_command();
            let header = Header::at(cldnav_schema::now_ns(), &self.s.frame_id);
            let d = diagnostics(header, &self.s.prefix, self.plan.as_ref(), &cmd, &self.counters, &self.latency);
            let _ = self.ports.diagnostics.publish(d);
        }
    }

    fn send_cmd(&self, cmd: &Command) {
        let twist = Twist::planar(cmd.control[0], cmd.control[1]);
        let sent = match &self.ports.cmd_vel {
            CmdVel::Plain(p) => p.publish(twist).is_ok(),
            CmdVel::Stamped(p) => {
                let header = Header::at(cldnav_schema::now_ns(), &self.s.base_frame);
                p.publish(TwistStamped { header, twist }).is_ok()
            }
        };
        if !sent {
            warn!("cmd_vel could not be published");
        }
    }

    fn apply_parameter(&mut self, name: &str, value: &ParameterValue) {
        match self.s.with(name, value) {
            // The parameter services also report the values declared at start.
            Ok(s) if s == self.s => {}
            Ok(s) => {
                let scheme_changed = s.scheme != self.s.scheme;
                self.s = s;
                info!(parameter = name, ?value, "parameter set");
                if scheme_changed {
                    self.apply_scheme();
                }
            }
            Err(e) => warn!("{e}"),
        }
    }
}
