//! `std_msgs`: the header every stamped message starts with, colours, the empty message.

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Time;

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was taken.
    pub stamp: Time,
    /// The frame the data is in.
    pub frame_id: String,
}

impl Header {
    /// A header stamped `ns` after the Unix epoch in `frame_id`.
    pub fn at(ns: u64, frame_id: &str) -> Self {
        Self { stamp: Time::from_ns(ns), frame_id: frame_id.to_string() }
    }
}

/// `std_msgs/msg/ColorRGBA`, components in `[0, 1]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity.
    pub a: f32,
}

/// `std_msgs/msg/Empty`. ROS 2's IDL gives a struct without fields one `uint8` member
/// (`structure_needs_at_least_one_member`), so it is one byte on the wire.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Empty {
    /// Always zero.
    pub structure_needs_at_least_one_member: u8,
}
