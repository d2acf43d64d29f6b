//! The time window an input's stamp must lie in: the daemon refuses states older than 1 s, and a
//! stamp ahead of this machine's clock would have the daemon predict movers backwards (or hold a
//! pose that never ages). Stamps are on the clock of the machine the bridge runs on (ROS time is
//! the Unix epoch; a robot on another host needs synchronised clocks).

use thiserror::Error;

/// How far an input may lie ahead of this machine's clock, ns.
pub const AHEAD_NS: u64 = 500_000_000;
/// How old an input may be, ns (the daemon's own limit).
pub const STALE_NS: u64 = 1_000_000_000;

/// A stamp outside the window.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum StampError {
    /// Ahead of the clock.
    #[error("{what} is stamped {ahead_ms} ms ahead of this machine's clock (clocks not synchronised?)")]
    Ahead {
        /// Which input.
        what: &'static str,
        /// How far ahead, ms.
        ahead_ms: u64,
    },
    /// Too old.
    #[error("{what} is {age_ms} ms old, more than {} ms", STALE_NS / 1_000_000)]
    Stale {
        /// Which input.
        what: &'static str,
        /// Its age, ms.
        age_ms: u64,
    },
}

/// Refuses `stamp_ns` unless it lies in `[now - STALE_NS, now + AHEAD_NS]`.
pub fn check(what: &'static str, stamp_ns: u64, now_ns: u64) -> Result<(), StampError> {
    if stamp_ns > now_ns.saturating_add(AHEAD_NS) {
        return Err(StampError::Ahead { what, ahead_ms: (stamp_ns - now_ns) / 1_000_000 });
    }
    if now_ns.saturating_sub(stamp_ns) > STALE_NS {
        return Err(StampError::Stale { what, age_ms: (now_ns - stamp_ns) / 1_000_000 });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_far_ahead_or_old_are_refused() {
        let now = 10_000_000_000;
        assert!(check("odometry", now, now).is_ok());
        assert!(check("odometry", now + AHEAD_NS, now).is_ok());
        assert_eq!(
            check("scan", now + 1_800_000_000_000, now),
            Err(StampError::Ahead { what: "scan", ahead_ms: 1_800_000 })
        );
        assert_eq!(check("scan", now - 2_000_000_000, now), Err(StampError::Stale { what: "scan", age_ms: 2000 }));
        assert!(check("scan", u64::MAX, now).is_err());
        assert!(check("scan", 0, now).is_err());
    }
}
