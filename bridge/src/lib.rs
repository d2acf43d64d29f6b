//! `cldnav-ros2`: a ROS 2 node that drives a robot with the cldnav daemon.
//!
//! It is an ordinary client of the daemon over iceoryx2 on one side and a ROS 2 node (pure Rust,
//! ros2-client on RustDDS) on the other, so that the daemon never links DDS:
//!
//! - in: `nav_msgs/Odometry` (the robot's state), `geometry_msgs/PoseStamped` goals and
//!   `nav_msgs/Path` routes (the daemon's reference), `sensor_msgs/LaserScan` (through the
//!   perception crate) and `costmap_converter_msgs/ObstacleArrayMsg` (tracked obstacles);
//! - out: cmd_vel (`Twist` or `TwistStamped`), the local plan (`nav_msgs/Path`), markers and
//!   diagnostics; Nav2's `FollowPath` action is served.
//!
//! There is no tf: every pose and obstacle must be in one fixed frame (`frame_id`); a message in
//! another is refused with a log line naming both frames. The README's ROS 2 section has the
//! topics, parameters and what the robot does on each status.
#![deny(missing_docs)]

mod bridge;
pub mod cdr;
mod command;
mod diagnostics;
mod follow_path;
mod frames;
mod latency;
mod local_plan;
pub mod map_file;
mod markers;
pub mod msg;
mod node;
mod obstacle_array;
mod obstacle_set;
mod odometry;
mod ros_ports;
mod route;
mod scan_in;
pub mod settings;
mod stamps;

pub use bridge::{Bridge, RunError};
pub use node::{start, StartError};
pub use ros_ports::{name as ros_name, PortError};
pub use settings::{Settings, SettingsError, Topics};
