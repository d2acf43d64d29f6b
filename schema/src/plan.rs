//! The plan sample (daemon to robot) and its status codes.

use crate::capacity::{MAX_HORIZON, MAX_SENSORS, TEXT_LEN};
use iceoryx2::prelude::*;

/// How a plan ended, as carried on the wire (one byte).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum PlanStatusCode {
    /// Converged and verified.
    Ok = 0,
    /// Verified, but the MM loop stopped before converging.
    Degraded = 1,
    /// No convex program could be solved; a braking plan is attached.
    Infeasible = 2,
    /// The plan failed verification against the true shapes; a braking plan is attached.
    Unsafe = 3,
    /// The newest state was older than the daemon accepts; no plan is attached.
    StaleInput = 4,
    /// The input was refused; `reason` says why; no plan is attached.
    BadInput = 5,
    /// The robot already overlaps an obstacle; a recovery plan is attached (back out or brake):
    /// a robot stack should treat this as a fault to report, not as a plan to follow blindly.
    InCollision = 6,
    /// The robot has not progressed towards its goal over the planner's stall window and nothing
    /// it waits for moves: `reason` names the cause; the plan attached is the one the planner
    /// still recommends. A robot stack should report it and intervene (a person, a new goal).
    Stalled = 7,
    /// The plan failed verification and braking is predicted to be struck by a moving obstacle:
    /// the plan attached is the escape that keeps the most predicted clearance (driving on,
    /// turning away, reversing). `reason` names the mover and the escape, or says that no
    /// candidate is safe. Follow it: standing still is the predicted contact.
    Escape = 8,
}

impl PlanStatusCode {
    /// Decodes a byte, refusing unknown codes.
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => Self::Ok,
            1 => Self::Degraded,
            2 => Self::Infeasible,
            3 => Self::Unsafe,
            4 => Self::StaleInput,
            5 => Self::BadInput,
            6 => Self::InCollision,
            7 => Self::Stalled,
            8 => Self::Escape,
            _ => return None,
        })
    }

    /// Lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Degraded => "degraded",
            Self::Infeasible => "infeasible",
            Self::Unsafe => "unsafe",
            Self::StaleInput => "stale_input",
            Self::BadInput => "bad_input",
            Self::InCollision => "in_collision",
            Self::Stalled => "stalled",
            Self::Escape => "escape",
        }
    }
}

/// Whether the robot is getting anywhere, as the planner's progress monitor judges it over its
/// stall window (`PlanSample::progress`, one byte).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum ProgressCode {
    /// Not judged yet (the window is not covered) or not judged at all (refused input).
    Unknown = 0,
    /// Progress towards the goal over the window.
    Advancing = 1,
    /// Stopped while a moving obstacle is near: waiting for it (the status is not `Stalled`).
    Waiting = 2,
    /// Stopped short of the goal with nothing to wait for (the status is `Stalled` unless the
    /// plan has a worse status of its own).
    Stalled = 3,
    /// Within the goal tolerance.
    AtGoal = 4,
}

impl ProgressCode {
    /// Decodes a byte, refusing unknown codes.
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => Self::Unknown,
            1 => Self::Advancing,
            2 => Self::Waiting,
            3 => Self::Stalled,
            4 => Self::AtGoal,
            _ => return None,
        })
    }

    /// Lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Unknown => "unknown",
            Self::Advancing => "advancing",
            Self::Waiting => "waiting",
            Self::Stalled => "stalled",
            Self::AtGoal => "at_goal",
        }
    }
}

/// Bit of [`PlanSample::deadline`]: the deadline stopped MM early (the status is `Degraded` with
/// reason `deadline` when the plan verified; `Unsafe` with a braking plan otherwise).
pub const DEADLINE_CUT_SHORT: u8 = 1;
/// Bit of [`PlanSample::deadline`]: the replan took longer than its deadline all the same.
pub const DEADLINE_OVERRAN: u8 = 2;

/// The objective's terms at the plan (see the planner's `ObjectiveBreakdown`).
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cldnav::ObjectiveWire/1")]
pub struct ObjectiveWire {
    /// C0 tracking.
    pub c0: f64,
    /// C1 communication.
    pub c1: f64,
    /// C2 learning.
    pub c2: f64,
    /// C3 safety.
    pub c3: f64,
    /// Speed tracking.
    pub speed: f64,
    /// Smoothness.
    pub smoothness: f64,
    /// Weighted total.
    pub total: f64,
}

/// One plan.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cldnav::PlanSample/1")]
pub struct PlanSample {
    /// The daemon instance that planned it.
    pub epoch: u64,
    /// Increases by one per plan of this daemon instance.
    pub sequence: u64,
    /// Epoch of the state this plan answers.
    pub state_epoch: u64,
    /// Sequence number of the state this plan answers.
    pub state_sequence: u64,
    /// When the plan was published, ns since the Unix epoch.
    pub stamp_ns: u64,
    /// When the daemon took the answered state from its buffer, ns since the Unix epoch
    /// (`stamp_ns - received_ns - solve_us` is the daemon's own processing time).
    pub received_ns: u64,
    /// Version of the mission configuration in force (incremented by every applied control
    /// request).
    pub config_version: u64,
    /// Wall time of the solve, microseconds.
    pub solve_us: u64,
    /// A [`PlanStatusCode`].
    pub status: u8,
    /// A [`ProgressCode`].
    pub progress: u8,
    /// What the deadline did: [`DEADLINE_CUT_SHORT`] and/or [`DEADLINE_OVERRAN`] (0: the replan
    /// finished within its deadline; `solve_us` says how long it took).
    pub deadline: u8,
    /// Zero.
    pub reserved: [u8; 1],
    /// MM iterations.
    pub mm_iterations: u32,
    /// Steps of the horizon in use (`states` holds `horizon + 1`).
    pub horizon: u32,
    /// Sensors in use in `rates`.
    pub sensors: u32,
    /// Bytes of `reason` in use.
    pub reason_len: u32,
    /// Why (for `BadInput`, `StaleInput`, `Unsafe`, `Infeasible`, `InCollision`, `Stalled`),
    /// UTF-8.
    pub reason: [u8; TEXT_LEN],
    /// The objective's terms.
    pub objective: ObjectiveWire,
    /// `s_0 .. s_H`, world frame.
    pub states: [[f64; 3]; MAX_HORIZON + 1],
    /// `u_0 .. u_{H-1}`.
    pub controls: [[f64; 2]; MAX_HORIZON],
    /// Exact clearance of steps `1..=H` to the nearest obstacle, metres.
    pub clearance: [f64; MAX_HORIZON],
    /// Predicted spectral efficiency per sensor and step `1..=H`, bit/s/Hz.
    pub rates: [[f64; MAX_HORIZON]; MAX_SENSORS],
}

impl PlanSample {
    /// The status, if the byte is a known code.
    pub fn status_code(&self) -> Option<PlanStatusCode> {
        PlanStatusCode::from_u8(self.status)
    }

    /// The progress state, if the byte is a known code.
    pub fn progress_code(&self) -> Option<ProgressCode> {
        ProgressCode::from_u8(self.progress)
    }

    /// The reason text.
    pub fn reason(&self) -> String {
        crate::read_text(&self.reason, self.reason_len)
    }

    /// The states in use.
    pub fn states(&self) -> &[[f64; 3]] {
        let h = (self.horizon as usize).min(MAX_HORIZON);
        if self.horizon == 0 {
            &[]
        } else {
            &self.states[..h + 1]
        }
    }

    /// The controls in use.
    pub fn controls(&self) -> &[[f64; 2]] {
        &self.controls[..(self.horizon as usize).min(MAX_HORIZON)]
    }

    /// The clearances in use.
    pub fn clearance(&self) -> &[f64] {
        &self.clearance[..(self.horizon as usize).min(MAX_HORIZON)]
    }
}
