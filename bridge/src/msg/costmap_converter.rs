//! `costmap_converter_msgs/msg/ObstacleArrayMsg`: convex obstacles with velocities, the message teb's
//! and RDA's ROS users already publish from their trackers. No wheel carries it; the fields are
//! those of costmap_converter's ROS 2 branch, in order.

use serde::{Deserialize, Serialize};

use super::geometry_msgs::{Polygon, Quaternion, TwistWithCovariance};
use super::std_msgs::Header;

/// `costmap_converter_msgs/msg/ObstacleMsg`: a point (one vertex, with `radius` a circle), a line (two)
/// or a polygon (three or more), and its velocity.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ObstacleMsg {
    /// Stamp and frame.
    pub header: Header,
    /// The outline, in `header.frame_id`.
    pub polygon: Polygon,
    /// Radius about a point or a line, metres.
    pub radius: f64,
    /// The tracker's identity of the obstacle.
    pub id: i64,
    /// Orientation of the obstacle (not needed: the outline is in the fixed frame).
    pub orientation: Quaternion,
    /// Velocity of the obstacle with its covariance, in the fixed frame.
    pub velocities: TwistWithCovariance,
}

/// `costmap_converter_msgs/msg/ObstacleArrayMsg`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ObstacleArrayMsg {
    /// Stamp and frame.
    pub header: Header,
    /// The obstacles.
    pub obstacles: Vec<ObstacleMsg>,
}
