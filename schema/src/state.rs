//! The robot state sample (robot to daemon).

use iceoryx2::prelude::*;

/// The robot's measured state.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cldnav::StateSample/1")]
pub struct StateSample {
    /// Identifies the publishing process instance (e.g. its start time in ns): sequence numbers
    /// restart with a restarted publisher, the epoch tells them apart.
    pub epoch: u64,
    /// Increases by one per sample of this epoch.
    pub sequence: u64,
    /// Measurement time, ns since the Unix epoch ([`crate::now_ns`]).
    pub stamp_ns: u64,
    /// Pose `(x, y, theta)`, metres and radians, world frame.
    pub pose: [f64; 3],
    /// The control being applied now `(v, psi)`.
    pub control: [f64; 2],
}
