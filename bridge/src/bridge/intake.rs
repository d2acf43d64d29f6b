//! ROS inputs into the bridge's state, and the states and obstacle sets sent to the daemon.
//!
//! Each kind of input is checked (frame, numbers, a stamp within 0.5 s ahead and 1 s behind
//! this machine's clock) and refused with its reason otherwise. Of scans, goals and paths only
//! the newest waiting one counts. A dynamic obstacle source (scans, the obstacle topic) older
//! than 1 s is left out of the set; a scan source that has gone silent holds the robot.

use std::time::{Duration, Instant};

use super::{Bridge, SentState, Source};
use crate::latency::arrival;
use crate::obstacle_set::{merged, Shapes};
use crate::odometry::robot_state;
use crate::scan_in::{self, Placing};
use crate::stamps::{self, STALE_NS};
use crate::{obstacle_array, route};

/// An obstacle set is re-sent at least this often (the daemon refuses one older than 1 s).
const OBSTACLES_EVERY: Duration = Duration::from_millis(400);
/// Without an obstacle set sent for this long no state is sent: the robot is held.
const OBSTACLES_LOST: Duration = Duration::from_secs(1);

/// The newest message waiting on `sub`; messages that cannot be decoded are refused and counted.
macro_rules! newest {
    ($self:ident, $sub:expr, $kind:literal) => {{
        let mut newest = None;
        loop {
            match $sub.take() {
                Ok(Some((m, _))) => newest = Some(m),
                Ok(None) => break,
                Err(e) => $self.refused($kind, format!("{} message not decoded: {e}", $kind)),
            }
        }
        newest
    }};
}

impl Bridge {
    pub(super) fn take_inputs(&mut self) {
        let odometry = self.take_odometry();
        self.try_pending_route();
        if odometry && Instant::now() >= self.next_replan {
            self.send_state();
        }
        if let Some(scan) = newest!(self, self.ports.scan, "scan") {
            let at = Placing {
                laser_frame: &self.s.laser_frame,
                mounting: self.s.laser_pose,
                poses: &self.poses,
                now_ns: cldnav_schema::now_ns(),
            };
            match scan_in::perceive(&mut self.perception, &scan, &at) {
                Ok((stamp, seen)) => {
                    self.counters.scans += 1;
                    self.seen = Source { shapes: Shapes::moving(seen.polygons, seen.motions), stamp_ns: Some(stamp) };
                    self.send_obstacles();
                }
                // A scan before the first odometry is early, not bad: dropped, not counted as
                // refused (DDS discovery can match the scan's publisher first).
                Err(e @ scan_in::ScanInError::NoPose) => self.warn_limited("scan", &e.to_string()),
                Err(e) => self.refused("scan", e.to_string()),
            }
        }
        if let Some(array) = newest!(self, self.ports.obstacles, "obstacles") {
            let stamp = array
                .header
                .stamp
                .to_ns()
                .ok_or_else(|| "obstacle array stamp is not a time after the Unix epoch".to_string());
            let checked = stamp.and_then(|t| {
                stamps::check("obstacle array", t, cldnav_schema::now_ns()).map(|()| t).map_err(|e| e.to_string())
            });
            match checked.and_then(|t| {
                obstacle_array::polygons(&array, &self.s.frame_id).map(|s| (t, s)).map_err(|e| e.to_string())
            }) {
                Ok((t, shapes)) => {
                    self.tracked = Source { shapes, stamp_ns: Some(t) };
                    self.send_obstacles();
                }
                Err(why) => self.refused("obstacles", why),
            }
        }
        if let Some(goal) = newest!(self, self.ports.goal, "goal_pose") {
            match route::goal_reference(&goal, &self.s.frame_id) {
                Ok(waypoints) => self.request_route(waypoints, None),
                Err(e) => self.refused("goal_pose", e.to_string()),
            }
        }
        if let Some(path) = newest!(self, self.ports.path, "path") {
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

    /// Takes the waiting odometry; whether a new pose came.
    fn take_odometry(&mut self) -> bool {
        let mut taken = false;
        loop {
            let (odom, info) = match self.ports.odom.take() {
                Ok(Some(m)) => m,
                Ok(None) => return taken,
                Err(e) => {
                    self.refused("odometry", format!("odometry message not decoded: {e}"));
                    continue;
                }
            };
            let state = robot_state(&odom, &self.s.frame_id, &self.s.base_frame).map_err(|e| e.to_string());
            let state = state.and_then(|s| {
                stamps::check("odometry", s.stamp_ns, cldnav_schema::now_ns()).map(|()| s).map_err(|e| e.to_string())
            });
            match state {
                Ok(s) if self.poses.push(s) => {
                    self.odom_at = Some(arrival(&info, Instant::now(), cldnav_schema::now_ns()));
                    taken = true;
                }
                Ok(_) => self.refused("odometry", "odometry out of order (not newer than the newest) dropped".into()),
                Err(why) => self.refused("odometry", why),
            }
        }
    }

    /// Why the robot must be held for its sensors: a scan source heard from before and silent
    /// for more than 1 s.
    pub(super) fn silent_sensor(&self) -> Option<String> {
        let stamp = self.seen.stamp_ns?;
        let age = cldnav_schema::now_ns().saturating_sub(stamp);
        (age > STALE_NS).then(|| format!("no scan for {:.1} s", age as f64 * 1e-9))
    }

    pub(super) fn send_state(&mut self) {
        let fresh = self.odom_at.is_some_and(|t| t.elapsed().as_secs_f64() <= self.s.odom_timeout_s);
        if self.route.is_none() || !fresh {
            return;
        }
        if self.set_sent_at.is_none_or(|t| t.elapsed() >= OBSTACLES_EVERY) {
            self.send_obstacles();
        }
        if self.set_sent_at.is_none_or(|t| t.elapsed() >= OBSTACLES_LOST) {
            self.refused("daemon", "no obstacle set reached the daemon for 1 s: no state sent".into());
            return;
        }
        self.publish_state();
    }

    pub(super) fn publish_state(&mut self) {
        let (Some(state), Some(odom_at)) = (self.poses.newest().copied(), self.odom_at) else { return };
        self.next_replan = Instant::now() + Duration::from_secs_f64(1.0 / self.s.replan_rate_hz);
        match self.client.publish_state_at(state.pose, state.control, state.stamp_ns) {
            Ok(seq) => {
                self.counters.states += 1;
                if self.sent.len() == 64 {
                    self.sent.pop_front();
                }
                self.sent.push_back(SentState { seq, stamp_ns: state.stamp_ns, arrived: odom_at, at: Instant::now() });
            }
            Err(e) => self.refused("daemon", format!("state not sent: {e}")),
        }
    }

    /// Sends the map, the tracked obstacles and the scan's, each dynamic source only while it
    /// is fresh, stamped with the oldest fresh dynamic stamp (now with none).
    pub(super) fn send_obstacles(&mut self) {
        let now = cldnav_schema::now_ns();
        let fresh = |s: &Source| s.stamp_ns.filter(|t| now.saturating_sub(*t) <= STALE_NS);
        let empty = Shapes::default();
        let (tracked, seen) = (fresh(&self.tracked), fresh(&self.seen));
        let parts = [
            &self.map,
            if tracked.is_some() { &self.tracked.shapes } else { &empty },
            if seen.is_some() { &self.seen.shapes } else { &empty },
        ];
        let (set, dropped) = merged(&parts);
        let stamp = tracked.into_iter().chain(seen).min().unwrap_or(now);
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
}
