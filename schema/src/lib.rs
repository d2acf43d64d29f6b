//! cldnav's wire schema: the `#[repr(C)]` zero-copy sample types that travel over iceoryx2,
//! their capacities, the service names and settings (one place, so that every process opens a
//! service identically), and the validation of every incoming sample with typed errors.
//!
//! No solver and no geometry library: this crate is what every robot stack links, through the
//! client crate.
#![deny(missing_docs)]

pub mod capacity;
pub mod control;
pub mod layout;
pub mod motion;
pub mod obstacles;
pub mod plan;
pub mod services;
pub mod state;
pub mod validate;

pub use capacity::*;
pub use control::{ControlKind, ControlRequest, ControlResponse, SchemeCode, WeightsWire};
pub use motion::MotionWire;
pub use obstacles::{ObstacleSample, PolygonWire};
pub use plan::{ObjectiveWire, PlanSample, PlanStatusCode, ProgressCode, DEADLINE_CUT_SHORT, DEADLINE_OVERRAN};
pub use services::{Service, DEFAULT_PREFIX};
pub use state::StateSample;

/// Nanoseconds since the Unix epoch on this machine's real-time clock: the time base of every
/// sample's `stamp_ns` (all processes of one system share it).
pub fn now_ns() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
}

/// Copies `text` into a fixed byte buffer, cut at a character boundary, and returns the length
/// written (wire strings are UTF-8 with an explicit length).
pub fn write_text(buffer: &mut [u8], text: &str) -> u32 {
    let mut end = text.len().min(buffer.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    buffer[..end].copy_from_slice(&text.as_bytes()[..end]);
    end as u32
}

/// Reads a wire string written by [`write_text`] (lossy on invalid UTF-8, clamped length).
pub fn read_text(buffer: &[u8], len: u32) -> String {
    String::from_utf8_lossy(&buffer[..(len as usize).min(buffer.len())]).into_owned()
}
