//! Capacities of the wire types. An input over a capacity is refused with a clear status,
//! never truncated.

/// Most obstacles in one obstacle sample.
pub const MAX_OBSTACLES: usize = 64;
/// Most vertices of one obstacle polygon.
pub const MAX_VERTICES: usize = 16;
/// Longest planning horizon (steps).
pub const MAX_HORIZON: usize = 64;
/// Most sensors.
pub const MAX_SENSORS: usize = 8;
/// Most waypoints of a reference path sent by a control request.
pub const MAX_WAYPOINTS: usize = 64;
/// Bytes of a reason or message string.
pub const TEXT_LEN: usize = 192;
/// Largest coordinate magnitude accepted, metres (beyond it geometry loses its precision).
pub const MAX_COORDINATE: f64 = 1e6;
