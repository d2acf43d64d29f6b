//! The ROS 2 message types the bridge speaks, written from their `.msg` definitions (Kilted),
//! one file per ROS package. Field order is the wire order: CDR has no field names, so a field
//! out of place is a different message. `tests/golden_bytes.rs` holds every type's encoding
//! against `rclpy.serialization` (nav2_msgs and costmap_converter have no wheel: their layouts
//! are checked byte by byte against the definitions instead).

pub mod builtin_interfaces;
pub mod costmap_converter;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod nav2_msgs;
pub mod nav_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod visualization_msgs;
