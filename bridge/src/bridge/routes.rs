//! Routes: a goal, a path or a FollowPath goal made the daemon's reference, and the scheme.
//!
//! The daemon starts a reference where the newest state it took puts the robot, so each route
//! is preceded by a state of the robot as it is now, and is given only once the daemon answered
//! that state (a route that comes before any odometry waits up to [`ROUTE_WAIT`] for it). While
//! the route is being set the robot is held. A route refused, or not answered, leaves no route
//! in force: the robot is held, and the goal it came with ends with the reason.

use std::time::{Duration, Instant};

use cldnav_client::schema::{ControlKind, SchemeCode};
use ros2_client::action::GoalId;
use tracing::{info, warn};

use super::{Bridge, Route};
use crate::command::Command;
use crate::follow_path::{Outcome, Request};
use crate::msg::nav2_msgs::FollowPathResult;
use crate::route::{self, RouteError};

/// How long a route waits for the first odometry.
const ROUTE_WAIT: Duration = Duration::from_secs(5);
/// How long the daemon may take to answer the state a route starts from, or the route itself.
const ANSWER_WAIT: Duration = Duration::from_secs(2);

/// A route that came before any odometry.
pub(super) struct PendingRoute {
    waypoints: Vec<[f64; 2]>,
    /// The FollowPath goal it belongs to, and the path's end.
    goal: Option<(GoalId, [f64; 2])>,
    until: Instant,
}

fn preempted(by: &str) -> Outcome {
    Outcome::aborted(FollowPathResult::UNKNOWN, format!("preempted by {by}"))
}

impl Bridge {
    /// Makes `waypoints` the route, now or once the first odometry came. It replaces a route
    /// still waiting and a FollowPath goal in progress (each ends preempted).
    pub(super) fn request_route(&mut self, waypoints: Vec<[f64; 2]>, goal: Option<(GoalId, [f64; 2])>) {
        let by = if goal.is_some() { "a new goal" } else { "a route from a topic" };
        if let Some((id, end)) = self.pending.take().and_then(|p| p.goal) {
            self.follow.started(id, end, Err(preempted(by)));
        }
        self.follow.end_active(preempted(by));
        self.pending = Some(PendingRoute { waypoints, goal, until: Instant::now() + ROUTE_WAIT });
        self.try_pending_route();
    }

    pub(super) fn try_pending_route(&mut self) {
        let Some(p) = &self.pending else { return };
        let no_pose = self.poses.newest().is_none();
        if no_pose && Instant::now() < p.until {
            return;
        }
        let Some(p) = self.pending.take() else { return };
        let outcome = if no_pose {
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

    /// Makes `waypoints` the daemon's reference; `Err` holds why not (no route is then in force).
    fn set_route(&mut self, waypoints: &[[f64; 2]]) -> Result<(), String> {
        self.route = None;
        self.plan = None;
        self.send_cmd(&Command::hold("setting the route"));
        let result = self.give_route(waypoints);
        if let Err(why) = &result {
            self.refused("route", why.clone());
        }
        result
    }

    fn give_route(&mut self, waypoints: &[[f64; 2]]) -> Result<(), String> {
        let epoch = self.prime_daemon().ok_or("the daemon did not answer the robot's state within 2 s")?;
        let mut request = cldnav_client::control_request(ControlKind::SetReference);
        let n = waypoints.len().min(request.waypoints.len());
        request.waypoint_count = n as u32;
        request.waypoints[..n].copy_from_slice(&waypoints[..n]);
        let r = self.client.control(&request, ANSWER_WAIT).map_err(|e| format!("the route could not be sent: {e}"))?;
        if r.accepted != 1 {
            return Err(format!("the daemon refused the route: {}", r.message()));
        }
        info!(waypoints = n, "route set: {}", r.message());
        self.route = Some(Route { version: r.config_version, epoch });
        self.next_replan = Instant::now();
        Ok(())
    }

    /// Sends the robot's state as it is now and waits for the plan answering it (not driven:
    /// it answers the reference before the route); the answering daemon's epoch, or `None`.
    fn prime_daemon(&mut self) -> Option<u64> {
        self.send_obstacles();
        let before = self.sent.back().map(|s| s.seq);
        self.publish_state();
        let primed = self.sent.back().map(|s| s.seq).filter(|s| Some(*s) != before)?;
        let deadline = Instant::now() + ANSWER_WAIT;
        while Instant::now() < deadline {
            if let Ok(Some(plan)) = self.client.next_plan(Duration::from_millis(50)) {
                if plan.state_sequence == primed && plan.state_epoch == self.client.epoch() {
                    return Some(plan.epoch);
                }
            }
        }
        None
    }

    pub(super) fn on_follow(&mut self, request: Request) {
        match request {
            Request::Start { id, path } => {
                let end = path.poses.last().map_or([0.0; 2], |p| [p.pose.position.x, p.pose.position.y]);
                match route::path_reference(&path, &self.s.frame_id) {
                    Ok(waypoints) => self.request_route(waypoints, Some((id, end))),
                    Err(RouteError::Frame(e)) => self.follow.started(id, end, Err(Outcome::tf_error(e.to_string()))),
                    Err(e) => self.follow.started(id, end, Err(Outcome::invalid_path(e.to_string()))),
                }
            }
            Request::Cancel { id } => {
                if self.pending.as_ref().is_some_and(|p| p.goal.is_some_and(|(g, _)| g == id)) {
                    self.pending = None;
                }
                if self.follow.is_active(id) {
                    self.route = None;
                    self.plan = None;
                }
                self.follow.stop(id);
            }
        }
    }

    pub(super) fn apply_scheme(&mut self) {
        let code = match self.s.scheme.as_str() {
            "pmm-commu" => SchemeCode::PmmCommu,
            "obca" => SchemeCode::Obca,
            "rda" => SchemeCode::Rda,
            "rda-commu" => SchemeCode::RdaCommu,
            "cld" => SchemeCode::Cld,
            _ => return,
        };
        match self.client.control(&cldnav_client::set_scheme_request(code), ANSWER_WAIT) {
            Ok(r) if r.accepted == 1 => info!(scheme = %self.s.scheme, "scheme set"),
            Ok(r) => warn!(scheme = %self.s.scheme, "the daemon refused the scheme: {}", r.message()),
            Err(e) => warn!(scheme = %self.s.scheme, error = %e, "the scheme could not be set"),
        }
    }
}
