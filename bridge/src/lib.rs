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

pub mod bridge;
pub mod cdr;
pub mod command;
pub mod diagnostics;
pub mod follow_path;
pub mod frames;
pub mod local_plan;
pub mod map_file;
pub mod markers;
pub mod msg;
pub mod node;
pub mod obstacle_array;
pub mod obstacle_set;
pub mod odometry;
pub mod ros_ports;
pub mod route;
pub mod scan_in;
pub mod settings;

pub use bridge::{Bridge, RunError};
pub use node::{start, StartError};
pub use settings::{Settings, SettingsError, Topics};
