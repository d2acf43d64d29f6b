//! cldnav's wire vocabulary: capacities, service names and plan status codes shared by the
//! daemon and every client. It depends on nothing of ours and on no solver or geometry library.
//!
//! The zero-copy sample types that travel over iceoryx2 are built on these (the daemon issue);
//! the capacities are fixed here so that an input over a capacity is refused, never truncated.
#![deny(missing_docs)]

/// Most obstacles in one obstacle sample.
pub const MAX_OBSTACLES: usize = 64;
/// Most vertices of one obstacle polygon.
pub const MAX_VERTICES: usize = 16;
/// Longest planning horizon (steps).
pub const MAX_HORIZON: usize = 64;
/// Most sensors.
pub const MAX_SENSORS: usize = 8;

/// The default prefix of the service names.
pub const DEFAULT_PREFIX: &str = "cldnav";

/// The services of the daemon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Service {
    /// Robot state, robot to daemon.
    State,
    /// Obstacle polygons, perception to daemon.
    Obstacles,
    /// Plans, daemon to robot.
    Plan,
    /// Control requests and responses.
    Control,
}

impl Service {
    /// The service's name under `prefix`: `<prefix>/<service>`.
    pub fn name(self, prefix: &str) -> String {
        let leaf = match self {
            Service::State => "state",
            Service::Obstacles => "obstacles",
            Service::Plan => "plan",
            Service::Control => "control",
        };
        format!("{prefix}/{leaf}")
    }
}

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
    /// The newest state is older than the daemon accepts.
    StaleInput = 4,
    /// The input was refused; the plan carries the reason.
    BadInput = 5,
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
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn service_names_live_under_the_prefix() {
        assert_eq!(Service::Plan.name(DEFAULT_PREFIX), "cldnav/plan");
        assert_eq!(Service::State.name("robot7"), "robot7/state");
    }

    #[test]
    fn status_codes_round_trip_and_unknown_codes_are_refused() {
        for code in 0..=5u8 {
            assert_eq!(PlanStatusCode::from_u8(code).map(|c| c as u8), Some(code));
        }
        assert_eq!(PlanStatusCode::from_u8(6), None);
    }
}
