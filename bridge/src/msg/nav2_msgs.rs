//! `nav2_msgs/action/FollowPath` (Jazzy and Kilted: the same file): what Nav2's controller
//! server serves and its behaviour trees call. No wheel carries it; the fields are those of the
//! `.action` file, in order.

use serde::{Deserialize, Serialize};

use super::nav_msgs::Path;
use super::std_msgs::Empty;

/// The goal: a path to follow and the plugins to follow it with (the bridge has one controller
/// and one goal checker: any id is accepted, see the README).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FollowPathGoal {
    /// The path.
    pub path: Path,
    /// The controller plugin's id.
    pub controller_id: String,
    /// The goal checker's id.
    pub goal_checker_id: String,
    /// The progress checker's id.
    pub progress_checker_id: String,
}

/// The result: an error code (`NONE` on success) and its text.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FollowPathResult {
    /// Empty.
    pub result: Empty,
    /// [`FollowPathResult::NONE`], ...
    pub error_code: u16,
    /// What went wrong.
    pub error_msg: String,
}

impl FollowPathResult {
    /// Success.
    pub const NONE: u16 = 0;
    /// Anything else.
    pub const UNKNOWN: u16 = 100;
    /// No such controller.
    pub const INVALID_CONTROLLER: u16 = 101;
    /// A transform failed (here: a frame other than the fixed one).
    pub const TF_ERROR: u16 = 102;
    /// The path cannot be followed (empty, not finite, into an obstacle).
    pub const INVALID_PATH: u16 = 103;
    /// The goal took too long.
    pub const PATIENCE_EXCEEDED: u16 = 104;
    /// The robot stopped progressing (the daemon's `Stalled`).
    pub const FAILED_TO_MAKE_PROGRESS: u16 = 105;
    /// No safe control (the daemon's `Unsafe` or `InCollision`, or no plan in time).
    pub const NO_VALID_CONTROL: u16 = 106;
    /// The controller took too long.
    pub const CONTROLLER_TIMED_OUT: u16 = 107;

    /// A result with `code` and `message`.
    pub fn with(code: u16, message: impl Into<String>) -> Self {
        Self { result: Empty::default(), error_code: code, error_msg: message.into() }
    }
}

/// Feedback while following.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FollowPathFeedback {
    /// Straight-line distance from the robot to the path's end, metres.
    pub distance_to_goal: f32,
    /// The robot's measured forward speed, m/s.
    pub speed: f32,
}

impl ros2_client::Message for FollowPathGoal {}
impl ros2_client::Message for FollowPathResult {}
impl ros2_client::Message for FollowPathFeedback {}
