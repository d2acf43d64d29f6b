//! Nav2's `FollowPath` action, served so that a Nav2 behaviour tree can point at the bridge.
//!
//! The action's protocol runs on a thread of its own (ros2-client's asynchronous server); the
//! bridge's loop owns the daemon, so the two talk over channels: the action thread asks the loop
//! to start or cancel a goal ([`Request`]), the loop answers and sends feedback and the end of
//! the goal ([`Update`]). One goal at a time: a new goal preempts the one in progress (it ends
//! aborted, "preempted"), as Nav2's controller server replaces its goal.
//!
//! A goal ends succeeded when the daemon reports the robot at the goal; aborted with
//! `TF_ERROR` for a path in another frame, `INVALID_PATH` for one the bridge or the daemon
//! refuses (empty, not finite, into an obstacle), `FAILED_TO_MAKE_PROGRESS` when the robot has
//! been held as stalled for `abort_after_s`, `NO_VALID_CONTROL` when it has been held for any
//! other reason that long; canceled on a cancel request.

use std::sync::mpsc;
use std::time::Instant;

use futures::channel::mpsc as async_mpsc;
use futures::stream::FuturesUnordered;
use futures::{FutureExt, StreamExt};
use ros2_client::action::{AsyncActionServer, ExecutingGoalHandle, GoalEndStatus, GoalId};
use tracing::{info, warn};

use crate::command::{Command, HeldPlan};
use crate::msg::nav2_msgs::{FollowPathFeedback, FollowPathGoal, FollowPathResult};
use crate::msg::nav_msgs::Path;
use crate::odometry::RobotState;

/// How a goal ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Succeeded, aborted or canceled.
    pub status: GoalEndStatus,
    /// Nav2's error code and message.
    pub result: FollowPathResult,
}

impl Outcome {
    /// Aborted with Nav2's `code`.
    pub fn aborted(code: u16, message: String) -> Self {
        Self { status: GoalEndStatus::Aborted, result: FollowPathResult::with(code, message) }
    }

    /// A path in another frame.
    pub fn tf_error(message: String) -> Self {
        Self::aborted(FollowPathResult::TF_ERROR, message)
    }

    /// A path that cannot be followed.
    pub fn invalid_path(message: String) -> Self {
        Self::aborted(FollowPathResult::INVALID_PATH, message)
    }
}

/// From the action thread to the loop.
#[derive(Debug)]
pub enum Request {
    /// Follow `path` for goal `id`.
    Start {
        /// The goal.
        id: GoalId,
        /// Its path.
        path: Path,
    },
    /// Stop following goal `id`.
    Cancel {
        /// The goal.
        id: GoalId,
    },
}

/// From the loop to the action thread.
#[derive(Debug)]
pub enum Update {
    /// Progress on goal `id`.
    Feedback(GoalId, FollowPathFeedback),
    /// Goal `id` ended.
    Ended(GoalId, Outcome),
}

/// The goal the loop follows.
struct Active {
    id: GoalId,
    end: [f64; 2],
    held_since: Option<Instant>,
}

/// The loop's end of the action.
pub struct FollowLink {
    requests: mpsc::Receiver<Request>,
    updates: async_mpsc::UnboundedSender<Update>,
    active: Option<Active>,
}

/// The action thread's end.
pub struct ActionEnd {
    requests: mpsc::Sender<Request>,
    updates: async_mpsc::UnboundedReceiver<Update>,
}

/// A connected pair of ends.
pub fn link() -> (FollowLink, ActionEnd) {
    let (req_tx, req_rx) = mpsc::channel();
    let (up_tx, up_rx) = async_mpsc::unbounded();
    (FollowLink { requests: req_rx, updates: up_tx, active: None }, ActionEnd { requests: req_tx, updates: up_rx })
}

impl FollowLink {
    /// The next request from the action thread, if one waits.
    pub fn next_request(&mut self) -> Option<Request> {
        self.requests.try_recv().ok()
    }

    /// The loop's answer to a start: following towards `end`, or the goal's end at once.
    pub fn started(&mut self, id: GoalId, end: [f64; 2], outcome: Result<(), Outcome>) {
        if let Some(old) = self.active.take() {
            let preempted = Outcome::aborted(FollowPathResult::UNKNOWN, "preempted by a new goal".into());
            let _ = self.updates.unbounded_send(Update::Ended(old.id, preempted));
        }
        match outcome {
            Ok(()) => self.active = Some(Active { id, end, held_since: None }),
            Err(outcome) => {
                let _ = self.updates.unbounded_send(Update::Ended(id, outcome));
            }
        }
    }

    /// Whether goal `id` is the one followed.
    pub fn is_active(&self, id: GoalId) -> bool {
        self.active.as_ref().is_some_and(|a| a.id == id)
    }

    /// Whether a goal is followed.
    pub fn any_active(&self) -> bool {
        self.active.is_some()
    }

    /// Goal `id` was canceled.
    pub fn stop(&mut self, id: GoalId) {
        if self.is_active(id) {
            self.active = None;
        }
        let canceled = Outcome {
            status: GoalEndStatus::Canceled,
            result: FollowPathResult::with(FollowPathResult::NONE, "canceled"),
        };
        let _ = self.updates.unbounded_send(Update::Ended(id, canceled));
    }

    /// Ends the followed goal, if any, with `outcome`.
    pub fn end_active(&mut self, outcome: Outcome) {
        if let Some(a) = self.active.take() {
            let _ = self.updates.unbounded_send(Update::Ended(a.id, outcome));
        }
    }

    /// Feedback for the active goal, and its end when it has one; true when it ended. Without
    /// odometry no feedback is sent, but the goal still ends once the robot is held too long.
    pub fn update(
        &mut self,
        robot: Option<RobotState>,
        plan: Option<&HeldPlan>,
        cmd: &Command,
        abort_after_s: f64,
    ) -> bool {
        let Some(active) = self.active.as_mut() else { return false };
        if let Some(robot) = robot {
            let distance = (active.end[0] - robot.pose[0]).hypot(active.end[1] - robot.pose[1]);
            let feedback = FollowPathFeedback { distance_to_goal: distance as f32, speed: robot.control[0] as f32 };
            let _ = self.updates.unbounded_send(Update::Feedback(active.id, feedback));
        }
        let at_goal = plan.is_some_and(|p| p.progress == Some(cldnav_schema::ProgressCode::AtGoal));
        let outcome = if at_goal {
            Some(Outcome {
                status: GoalEndStatus::Succeeded,
                result: FollowPathResult::with(FollowPathResult::NONE, ""),
            })
        } else if let Some(why) = &cmd.held {
            let since = *active.held_since.get_or_insert_with(Instant::now);
            (since.elapsed().as_secs_f64() > abort_after_s).then(|| {
                let code = if cmd.stalled {
                    FollowPathResult::FAILED_TO_MAKE_PROGRESS
                } else {
                    FollowPathResult::NO_VALID_CONTROL
                };
                Outcome::aborted(code, why.clone())
            })
        } else {
            active.held_since = None;
            None
        };
        let Some(outcome) = outcome else { return false };
        let _ = self.updates.unbounded_send(Update::Ended(active.id, outcome));
        self.active = None;
        true
    }
}

type Server = AsyncActionServer<FollowPathGoal, FollowPathResult, FollowPathFeedback>;

/// Serves the action until the loop's end is dropped.
pub async fn serve(server: Server, mut end: ActionEnd) {
    let mut executing: Vec<ExecutingGoalHandle<FollowPathGoal>> = Vec::new();
    // Results wait for the client's result request (up to 5 s, as ros2-client's examples do)
    // beside new goals and cancels, not in front of them.
    let mut finishing = FuturesUnordered::new();
    loop {
        futures::select! {
            goal = server.receive_new_goal().fuse() => {
                let handle = match goal {
                    Ok(h) => h,
                    Err(e) => { warn!(error = %e, "FollowPath goal not read"); continue }
                };
                let id = handle.goal_id();
                let Some(goal) = server.get_new_goal(handle.clone()) else { continue };
                let running = match server.accept_goal(handle).await {
                    Ok(accepted) => server.start_executing_goal(accepted).await,
                    Err(e) => Err(e),
                };
                let running = match running {
                    Ok(r) => r,
                    Err(e) => { warn!(goal = ?id, error = ?e, "FollowPath goal could not be accepted"); continue }
                };
                info!(goal = ?id, poses = goal.path.poses.len(), controller = %goal.controller_id, "FollowPath goal accepted");
                executing.push(running);
                if end.requests.send(Request::Start { id, path: goal.path }).is_err() {
                    return;
                }
            }
            cancel = server.receive_cancel_request().fuse() => {
                let cancel = match cancel {
                    Ok(c) => c,
                    Err(e) => { warn!(error = %e, "FollowPath cancel not read"); continue }
                };
                let ids: Vec<GoalId> = executing.iter().map(|h| h.goal_id()).filter(|id| cancel.contains_goal(id)).collect();
                if server.respond_to_cancel_requests(&cancel, ids.iter().copied()).await.is_err() {
                    warn!("FollowPath cancel response not sent");
                }
                for id in ids {
                    if end.requests.send(Request::Cancel { id }).is_err() {
                        return;
                    }
                }
            }
            update = end.updates.next() => {
                let Some(update) = update else { return };
                match update {
                    Update::Feedback(id, feedback) => {
                        if let Some(h) = executing.iter().find(|h| h.goal_id() == id) {
                            let _ = server.publish_feedback(h.clone(), feedback).await;
                        }
                    }
                    Update::Ended(id, outcome) => {
                        let Some(k) = executing.iter().position(|h| h.goal_id() == id) else { continue };
                        let h = executing.swap_remove(k);
                        info!(goal = ?id, code = outcome.result.error_code, message = %outcome.result.error_msg, "FollowPath goal ended");
                        let server = &server;
                        finishing.push(async move {
                            let sent = server.send_result_response(h, outcome.status, outcome.result).fuse();
                            let timeout = after(std::time::Duration::from_secs(5)).fuse();
                            futures::pin_mut!(sent, timeout);
                            futures::select! {
                                r = sent => if r.is_err() { warn!(goal = ?id, "FollowPath result not sent") },
                                _ = timeout => warn!(goal = ?id, "FollowPath result not requested within 5 s"),
                            }
                        });
                    }
                }
            }
            () = finishing.select_next_some() => {}
        }
    }
}

/// Completes after `d` (a sleeping thread: the action needs no timer runtime for this one wait).
fn after(d: std::time::Duration) -> futures::channel::oneshot::Receiver<()> {
    let (tx, rx) = futures::channel::oneshot::channel();
    std::thread::spawn(move || {
        std::thread::sleep(d);
        let _ = tx.send(());
    });
    rx
}
