//! One robot per prefix, on the daemon's side: the first publisher whose states (or obstacle
//! sets) the daemon hears is the robot's (perception's), and samples of any other publisher are
//! refused (dropped, counted, logged) while that one is connected and heard from. A plan then
//! always answers the bound robot's own state: a second process on the prefix, buggy or copying
//! the robot's epoch and sequence numbers, cannot change a single one of its plans.
//!
//! What this protects against: a second process of the same user that publishes on the prefix
//! by mistake (a second robot stack, a test tool left running). What it does not: a process of
//! the same user that means harm can open the shared memory itself and write into it; the OS
//! user is the trust boundary (README, "One robot per prefix").
//!
//! The bound publisher is gone, and the next one heard is bound, when iceoryx2 no longer lists
//! it (its process closed the port) or it has been silent for the stale window (its process
//! died: a dead process's port stays listed until someone removes its resources).

use std::time::{Duration, Instant};

use tracing::{info, warn};

/// A publisher, by the value of its iceoryx2 `PublisherId`.
pub(crate) type PublisherId = u128;

/// The publisher bound to one service of the prefix.
#[derive(Debug)]
pub(crate) struct Binding {
    /// `"state"` or `"obstacles"`, for the logs.
    what: &'static str,
    bound: Option<(PublisherId, Instant)>,
    /// Samples refused so far.
    refused: u64,
    /// When a refusal was last logged (at most one warning a second).
    warned: Option<Instant>,
}

impl Binding {
    /// No publisher bound yet.
    pub(crate) fn new(what: &'static str) -> Self {
        Self { what, bound: None, refused: 0, warned: None }
    }

    /// Whether a sample of `publisher`, taken at `now`, is the bound publisher's; binds it when
    /// none is bound, or when the bound one is gone (`connected` says it is no longer listed, or
    /// it has been silent for `gone_after`).
    pub(crate) fn admit(
        &mut self,
        publisher: PublisherId,
        now: Instant,
        gone_after: Duration,
        connected: impl Fn(PublisherId) -> bool,
    ) -> bool {
        match self.bound {
            Some((id, _)) if id == publisher => {
                self.bound = Some((id, now));
                true
            }
            Some((id, heard)) if connected(id) && now.duration_since(heard) < gone_after => {
                self.refuse(now);
                false
            }
            _ => {
                if self.bound.is_some() {
                    info!(what = self.what, "the bound publisher is gone; binding the next one");
                }
                self.bound = Some((publisher, now));
                true
            }
        }
    }

    /// Samples refused so far.
    pub(crate) fn refused(&self) -> u64 {
        self.refused
    }

    fn refuse(&mut self, now: Instant) {
        self.refused += 1;
        if self.warned.is_none_or(|t| now.duration_since(t) >= Duration::from_secs(1)) {
            self.warned = Some(now);
            warn!(
                what = self.what,
                refused = self.refused,
                "samples from a second publisher on this prefix are refused: one robot per prefix"
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GONE: Duration = Duration::from_secs(1);

    #[test]
    fn the_first_publisher_is_bound_and_a_second_refused_while_it_is_heard() {
        let t0 = Instant::now();
        let mut b = Binding::new("state");
        let listed = |_: PublisherId| true;
        assert!(b.admit(7, t0, GONE, listed), "the first one heard is bound");
        assert!(!b.admit(9, t0 + Duration::from_millis(10), GONE, listed), "a second is refused");
        assert!(b.admit(7, t0 + Duration::from_millis(900), GONE, listed));
        assert!(!b.admit(9, t0 + Duration::from_millis(1800), GONE, listed), "heard 0.9 s ago");
        assert_eq!(b.refused(), 2);
    }

    #[test]
    fn a_gone_publisher_is_replaced_by_the_next_one_heard() {
        let t0 = Instant::now();
        let mut b = Binding::new("state");
        assert!(b.admit(7, t0, GONE, |_| true));
        // Closed its port: no longer listed.
        assert!(b.admit(9, t0 + Duration::from_millis(10), GONE, |id| id != 7));
        assert!(!b.admit(7, t0 + Duration::from_millis(20), GONE, |_| true), "9 is the robot now");
        // Died: still listed, silent for the stale window.
        assert!(b.admit(11, t0 + Duration::from_millis(1100), GONE, |_| true));
    }
}
