//! Control requests (change weights, scheme, reference path, sensors at run time) and their
//! responses.

use crate::capacity::{MAX_WAYPOINTS, TEXT_LEN};
use iceoryx2::prelude::*;

/// What a control request changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum ControlKind {
    /// Replace all cost weights (`weights`).
    SetWeights = 1,
    /// Switch the scheme (`scheme`: a [`SchemeCode`]: 0 pmm-commu, 1 obca, 2 rda, 3 rda-commu,
    /// 4 cld).
    SetScheme = 2,
    /// Replace the reference path (`waypoints[..waypoint_count]`, the last one is the goal).
    SetReference = 3,
    /// Move sensor `sensor_index` to `sensor_position` and set its power `sensor_power_w`.
    SetSensor = 4,
    /// Set the replan deadline to `deadline_us` microseconds (0: back to the default, half of
    /// the step T0).
    SetDeadline = 5,
}

impl ControlKind {
    /// Decodes a byte.
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            1 => Self::SetWeights,
            2 => Self::SetScheme,
            3 => Self::SetReference,
            4 => Self::SetSensor,
            5 => Self::SetDeadline,
            _ => return None,
        })
    }
}

/// A navigation scheme, as carried in [`ControlRequest::scheme`] (one byte).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum SchemeCode {
    /// PMM+Commu: point-mass discs, tracking + communication.
    PmmCommu = 0,
    /// OBCA: shape-accurate dual constraints, fixed safety distance.
    Obca = 1,
    /// RDA: shape-accurate dual constraints, time-varying safety distance.
    Rda = 2,
    /// RDA+Commu: RDA plus communication.
    RdaCommu = 3,
    /// CLD: communication-and-learning dual-driven.
    Cld = 4,
}

impl SchemeCode {
    /// Decodes a byte, refusing unknown codes.
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => Self::PmmCommu,
            1 => Self::Obca,
            2 => Self::Rda,
            3 => Self::RdaCommu,
            4 => Self::Cld,
            _ => return None,
        })
    }
}

/// The cost weights (see the planner's `Weights`).
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cldnav::WeightsWire/1")]
pub struct WeightsWire {
    /// alpha0, tracking.
    pub tracking: f64,
    /// Heading inside tracking.
    pub heading: f64,
    /// Speed tracking.
    pub speed: f64,
    /// Smoothness.
    pub smoothness: f64,
    /// alpha1, communication.
    pub rate: f64,
    /// alpha2, learning.
    pub learning: f64,
    /// alpha3, safety.
    pub safety: f64,
}

/// A control request.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cldnav::ControlRequest/1")]
pub struct ControlRequest {
    /// A [`ControlKind`].
    pub kind: u8,
    /// The scheme for `SetScheme`, a [`SchemeCode`].
    pub scheme: u8,
    /// Zero.
    pub reserved: [u8; 2],
    /// Waypoints in use for `SetReference`.
    pub waypoint_count: u32,
    /// Sensor for `SetSensor`.
    pub sensor_index: u32,
    /// The deadline for `SetDeadline`, microseconds (0: the default).
    pub deadline_us: u32,
    /// New sensor position for `SetSensor`.
    pub sensor_position: [f64; 2],
    /// New sensor power for `SetSensor`, watts.
    pub sensor_power_w: f64,
    /// Weights for `SetWeights`.
    pub weights: WeightsWire,
    /// Waypoints for `SetReference`.
    pub waypoints: [[f64; 2]; MAX_WAYPOINTS],
}

/// The answer to a control request.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cldnav::ControlResponse/1")]
pub struct ControlResponse {
    /// 1 if applied, 0 if refused.
    pub accepted: u8,
    /// Zero.
    pub reserved: [u8; 3],
    /// Bytes of `message` in use.
    pub message_len: u32,
    /// The configuration version now in force.
    pub config_version: u64,
    /// What was applied, or why it was refused, UTF-8.
    pub message: [u8; TEXT_LEN],
}

impl ControlResponse {
    /// The message text.
    pub fn message(&self) -> String {
        crate::read_text(&self.message, self.message_len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scheme_codes_round_trip_through_their_byte() {
        for v in 0..=4u8 {
            let code = SchemeCode::from_u8(v).expect("a known code");
            assert_eq!(code as u8, v);
        }
        assert_eq!(SchemeCode::from_u8(5), None);
        assert_eq!(SchemeCode::Cld as u8, 4);
    }
}
