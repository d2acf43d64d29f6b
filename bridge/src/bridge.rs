//! The bridge's loop: ROS inputs to the daemon, the daemon's plans to ROS outputs.
//!
//! One thread does it all, so that the daemon's client (one per robot) needs no lock: it takes
//! every waiting ROS message, waits up to 1 ms for a plan (woken at once by the daemon's
//! plan-ready event), then sends what is due. A state goes to the daemon with the first odometry
//! after each replan period, stamped with the odometry's stamp; cmd_vel goes out at its rate and
//! at once on every new plan. No state is sent before a route is in force: the daemon's
//! scenario has a reference of its own, and the robot must not drive it.

use std::collections::VecDeque;
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use cldnav_client::schema::{ControlKind, SchemeCode};
use cldnav_client::{Client, ReceiveError};
use cldnav_perception::{Perception, PerceptionSettings};
use ros2_client::ParameterValue;
use tracing::{info, warn};

use crate::command::{command, Clock, Command, HeldPlan};
use crate::diagnostics::{diagnostics, Counters};
use crate::follow_path::{FollowLink, Outcome};
use crate::local_plan::local_plan;
use crate::markers::{markers, Scene};
use crate::msg::geometry_msgs::{Twist, TwistStamped};
use crate::msg::nav2_msgs::FollowPathResult;
use crate::msg::std_msgs::Header;
use crate::obstacle_set::{merged, Shapes};
use crate::odometry::{robot_state, PoseHistory};
use crate::ros_ports::{CmdVel, Ports};
use crate::settings::Settings;
use crate::{obstacle_array, route, scan_in};
use ros2_client::action::GoalId;

/// How long the loop waits for a plan before it looks at ROS again.
const POLL: Duration = Duration::from_millis(1);
/// An obstacle set is re-sent at least this often (the daemon refuses one older than 1 s).
const OBSTACLES_EVERY: Duration = Duration::from_millis(400);
/// A refusal of the same input kind is logged at most this often.
const LOG_EVERY: Duration = Duration::from_secs(5);

/// Why the bridge stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The daemon's client failed while waiting for a plan.
    #[error("the daemon's plan channel failed")]
    Receive(#[source] ReceiveError),
}

/// The bridge between one ROS node and one daemon.
pub struct Bridge {
    s: Settings,
    _node: ros2_client::Node,
    ports: Ports,
    client: Client,
    perception: Perception,
    map: Shapes,
    tracked: Shapes,
    seen: Shapes,
    sent_set: Shapes,
    dynamic_stamp_ns: Option<u64>,
    poses: PoseHistory,
    odom_at: Option<Instant>,
    /// The configuration version the route in force has (plans of older ones are not driven).
    route_version: Option<u64>,
    sent: VecDeque<(u64, u64)>,
    plan: Option<HeldPlan>,
    stalled_since: Option<Instant>,
    next_replan: Instant,
    next_cmd: Instant,
    next_diag: Instant,
    set_sent_at: Option<Instant>,
    counters: Counters,
    logged: Vec<(&'static str, Instant)>,
    params: Receiver<(String, ParameterValue)>,
    follow: FollowLink,
    pending: Option<PendingRoute>,
}

/// A route that came before any odometry: it waits for the first (the daemon starts a route
/// where the robot is) for [`ROUTE_WAIT`].
struct PendingRoute {
    waypoints: Vec<[f64; 2]>,
    /// The FollowPath goal it belongs to, and the path's end.
    goal: Option<(GoalId, [f64; 2])>,
    until: Instant,
}

/// How long a route waits for the first odometry.
const ROUTE_WAIT: Duration = Duration::from_secs(5);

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
        let Parts { settings, node, ports, client, map, params, follow } = parts;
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
            tracked: Shapes::default(),
            seen: Shapes::default(),
            sent_set: Shapes::default(),
            dynamic_stamp_ns: None,
            poses: PoseHistory::default(),
            odom_at: None,
            route_version: None,
            sent: VecDeque::new(),
            plan: None,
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
            match self.client.next_plan(POLL) {
                Ok(Some(plan)) => {
                    let answered = self.sent.iter().find(|(seq, _)| *seq == plan.state_sequence).map(|(_, t)| *t);
                    let current = self.route_version.is_some_and(|v| plan.config_version >= v);
                    if let (Some(stamp), true, true) = (answered, current, plan.state_epoch == self.client.epoch()) {
                        self.on_plan(HeldPlan::new(&plan, stamp, Instant::now()));
                    }
                }
                Ok(None) => {}
                Err(ReceiveError::Interrupted) => break,
                Err(e) => {
                    self.send_cmd(&Command { control: [0.0; 2], held: Some("bridge stopped".into()) });
                    return Err(RunError::Receive(e));
                }
            }
            self.tick();
        }
        info!("stopping: zero cmd_vel sent");
        self.send_cmd(&Command { control: [0.0; 2], held: Some("bridge stopped".into()) });
        Ok(())
    }

    fn refused(&mut self, kind: &'static str, why: String) {
        self.counters.refused_inputs += 1;
        self.counters.last_refusal = why.clone();
        let now = Instant::now();
        match self.logged.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, at)) if now.duration_since(*at) < LOG_EVERY => {}
            Some((_, at)) => {
                *at = now;
                warn!(input = kind, "{why}");
            }
            None => {
                self.logged.push((kind, now));
                warn!(input = kind, "{why}");
            }
        }
    }

    fn take_inputs(&mut self) {
        while let Ok(Some((odom, _))) = self.ports.odom.take() {
            match robot_state(&odom, &self.s.frame_id, &self.s.base_frame) {
                Ok(state) => {
                    self.poses.push(state);
                    self.odom_at = Some(Instant::now());
                }
                Err(e) => self.refused("odometry", e.to_string()),
            }
        }
        self.try_pending_route();
        if Instant::now() >= self.next_replan {
            self.send_state();
        }
        while let Ok(Some((scan, _))) = self.ports.scan.take() {
            match scan_in::perceive(&mut self.perception, &scan, &self.s.laser_frame, self.s.laser_pose, &self.poses) {
                Ok((stamp, seen)) => {
                    self.counters.scans += 1;
                    self.seen = Shapes::moving(seen.polygons, seen.motions);
                    self.dynamic_stamp_ns = Some(stamp);
                    self.send_obstacles();
                }
                Err(e) => self.refused("scan", e.to_string()),
            }
        }
        while let Ok(Some((array, _))) = self.ports.obstacles.take() {
            match obstacle_array::polygons(&array, &self.s.frame_id) {
                Ok(shapes) => {
                    self.tracked = shapes;
                    self.dynamic_stamp_ns = array.header.stamp.to_ns().or(self.dynamic_stamp_ns);
                    self.send_obstacles();
                }
                Err(e) => self.refused("obstacles", e.to_string()),
            }
        }
        while let Ok(Some((goal, _))) = self.ports.goal.take() {
            match route::goal_reference(&goal, &self.s.frame_id) {
                Ok(waypoints) => self.request_route(waypoints, None),
                Err(e) => self.refused("goal_pose", e.to_string()),
            }
        }
        while let Ok(Some((path, _))) = self.ports.path.take() {
            match route::path_reference(&path, &self.s.frame_id) {
                Ok(waypoints) => self.request_route(waypoints, None),
                Err(e) => self.refused("path", e.to_string()),
            }
        }
        while let Ok((name, value)) = self.params.try_recv() {
            self.apply_parameter(&name, &value);
        }
        while let Some(request) = self.follow.next_request() {
            self.on_follow(request);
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

    fn apply_scheme(&mut self) {
        let code = match self.s.scheme.as_str() {
            "pmm-commu" => SchemeCode::PmmCommu,
            "obca" => SchemeCode::Obca,
            "rda" => SchemeCode::Rda,
            "rda-commu" => SchemeCode::RdaCommu,
            "cld" => SchemeCode::Cld,
            _ => return,
        };
        match self.client.control(&cldnav_client::set_scheme_request(code), Duration::from_secs(1)) {
            Ok(r) if r.accepted == 1 => info!(scheme = %self.s.scheme, "scheme set"),
            Ok(r) => warn!(scheme = %self.s.scheme, "the daemon refused the scheme: {}", r.message()),
            Err(e) => warn!(scheme = %self.s.scheme, error = %e, "the scheme could not be set"),
        }
    }

    /// Makes `waypoints` the route, now or once the first odometry came; a route still waiting
    /// is replaced (its FollowPath goal, if any, ends preempted).
    fn request_route(&mut self, waypoints: Vec<[f64; 2]>, goal: Option<(GoalId, [f64; 2])>) {
        if let Some((id, end)) = self.pending.take().and_then(|p| p.goal) {
            let preempted = Outcome::aborted(FollowPathResult::UNKNOWN, "preempted by a new goal".into());
            self.follow.started(id, end, Err(preempted));
        }
        self.pending = Some(PendingRoute { waypoints, goal, until: Instant::now() + ROUTE_WAIT });
        self.try_pending_route();
    }

    fn try_pending_route(&mut self) {
        let Some(p) = &self.pending else { return };
        let expired = Instant::now() >= p.until;
        if self.poses.newest().is_none() && !expired {
            return;
        }
        let Some(p) = self.pending.take() else { return };
        let outcome = if expired && self.poses.newest().is_none() {
            let why = format!("no odometry within {ROUTE_WAIT:?}: the daemon starts a route where the robot is");
            self.refused("route", why.clone());
            Err(Outcome::aborted(FollowPathResult::NO_VALID_CONTROL, why))
        } else {
            self.set_route(&p.waypoints).map_err(Outcome::invalid_path)
        };
        if let Some((id, end)) = p.goal {
            self.follow.started(id, end, outcome);
        }
    }

    /// Makes `waypoints` the daemon's reference; `Err` holds the daemon's refusal.
    fn set_route(&mut self, waypoints: &[[f64; 2]]) -> Result<(), String> {
        // The daemon starts a reference where the newest state it took puts the robot.
        if self.sent.is_empty() {
            self.prime_daemon();
        }
        let mut request = cldnav_client::control_request(ControlKind::SetReference);
        let n = waypoints.len().min(request.waypoints.len());
        request.waypoint_count = n as u32;
        request.waypoints[..n].copy_from_slice(&waypoints[..n]);
        match self.client.control(&request, Duration::from_secs(1)) {
            Ok(r) if r.accepted == 1 => {
                info!(waypoints = n, "route set: {}", r.message());
                self.route_version = Some(r.config_version);
                self.plan = None;
                self.next_replan = Instant::now();
                Ok(())
            }
            Ok(r) => {
                let why = format!("the daemon refused the route: {}", r.message());
                self.refused("route", why.clone());
                Err(why)
            }
            Err(e) => {
                let why = format!("the route could not be sent: {e}");
                self.refused("route", why.clone());
                Err(why)
            }
        }
    }

    /// Sends the newest odometry as a state so that the daemon knows where the robot is, and
    /// waits (up to 1 s) for the plan that shows the daemon took it (not driven: it answers the
    /// scenario's own reference).
    fn prime_daemon(&mut self) {
        self.send_obstacles();
        self.publish_state();
        let deadline = Instant::now() + Duration::from_secs(1);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.client.next_plan(Duration::from_millis(50)) {
                return;
            }
        }
    }

    fn send_state(&mut self) {
        let fresh = self.odom_at.is_some_and(|t| t.elapsed().as_secs_f64() <= self.s.odom_timeout_s);
        if self.route_version.is_none() || !fresh {
            return;
        }
        if self.set_sent_at.is_none_or(|t| t.elapsed() >= OBSTACLES_EVERY) {
            self.send_obstacles();
        }
        self.publish_state();
    }

    fn publish_state(&mut self) {
        let Some(state) = self.poses.newest().copied() else { return };
        self.next_replan = Instant::now() + Duration::from_secs_f64(1.0 / self.s.replan_rate_hz);
        match self.client.publish_state_at(state.pose, state.control, state.stamp_ns) {
            Ok(seq) => {
                self.counters.states += 1;
                if self.sent.len() == 64 {
                    self.sent.pop_front();
                }
                self.sent.push_back((seq, state.stamp_ns));
            }
            Err(e) => self.refused("daemon", format!("state not sent: {e}")),
        }
    }

    fn send_obstacles(&mut self) {
        let (set, dropped) = merged(&[&self.map, &self.tracked, &self.seen]);
        let stamp = self.dynamic_stamp_ns.unwrap_or_else(cldnav_schema::now_ns);
        match self.client.publish_obstacles_at(&set.polygons, &set.motions, stamp) {
            Ok(_) => {
                self.counters.obstacle_sets += 1;
                self.counters.obstacles_dropped += dropped as u64;
                self.sent_set = set;
                self.set_sent_at = Some(Instant::now());
            }
            Err(e) => self.refused("daemon", format!("obstacles not sent: {e}")),
        }
    }

    fn on_plan(&mut self, plan: HeldPlan) {
        self.counters.plans += 1;
        let stalled = plan.status == Some(cldnav_schema::PlanStatusCode::Stalled);
        self.stalled_since = if stalled { self.stalled_since.or(Some(plan.received)) } else { None };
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
        self.plan = Some(plan);
        self.next_cmd = Instant::now();
    }

    fn current_command(&self) -> Command {
        let now = Instant::now();
        let clock = Clock {
            now_ns: cldnav_schema::now_ns(),
            now,
            odom_age: self.odom_at.map(|t| now.saturating_duration_since(t)),
            stalled_since: self.stalled_since,
        };
        if self.route_version.is_none() {
            return Command { control: [0.0; 2], held: Some("no goal or path yet".into()) };
        }
        command(self.plan.as_ref(), clock, &self.s)
    }

    fn tick(&mut self) {
        let now = Instant::now();
        if now >= self.next_cmd {
            self.next_cmd = now + Duration::from_secs_f64(1.0 / self.s.cmd_rate_hz);
            let cmd = self.current_command();
            self.send_cmd(&cmd);
            self.report_follow(&cmd);
        }
        if now >= self.next_diag {
            self.next_diag = now + Duration::from_secs(1);
            let cmd = self.current_command();
            let header = Header::at(cldnav_schema::now_ns(), &self.s.frame_id);
            let d = diagnostics(header, &self.s.prefix, self.plan.as_ref(), &cmd, &self.counters);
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

    fn on_follow(&mut self, request: crate::follow_path::Request) {
        use crate::follow_path::Request;
        match request {
            Request::Start { id, path } => {
                let end = path.poses.last().map_or([0.0; 2], |p| [p.pose.position.x, p.pose.position.y]);
                match route::path_reference(&path, &self.s.frame_id) {
                    Ok(waypoints) => self.request_route(waypoints, Some((id, end))),
                    Err(route::RouteError::Frame(e)) => {
                        self.follow.started(id, end, Err(Outcome::tf_error(e.to_string())))
                    }
                    Err(e) => self.follow.started(id, end, Err(Outcome::invalid_path(e.to_string()))),
                }
            }
            Request::Cancel { id } => {
                self.follow.stop(id);
                self.route_version = None;
                self.plan = None;
            }
        }
    }

    fn report_follow(&mut self, cmd: &Command) {
        let (Some(robot), Some(plan)) = (self.poses.newest().copied(), self.plan.as_ref()) else { return };
        let at_goal = plan.progress == Some(cldnav_schema::ProgressCode::AtGoal);
        if self.follow.update(robot, plan, cmd, at_goal, self.s.abort_after_s) {
            // The goal ended: the route is no longer followed.
            self.route_version = None;
            self.plan = None;
        }
    }
}
