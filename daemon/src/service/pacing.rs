//! When the daemon looks for input: a short spin after each plan, a clear-and-look before
//! every block, and, for a robot that publishes periodically, a sleep until shortly before its
//! next state is due followed by polling through the due time.
//!
//! The forecast: robots publish their state periodically; once the daemon has seen two equal
//! gaps between states it expects the next one a gap after the last, blocks until shortly
//! before that and polls through it, so that a state arriving on time finds the daemon awake
//! instead of paying a blocked process's wake-up, which on virtual machines that halt an idle
//! CPU costs far more than a poll (evidence: docs/latency.md, section "What costs what on these
//! machines").

use std::time::{Duration, Instant};

use iceoryx2_bb_posix::signal::SignalHandler;

use super::ports::{Ports, WaitError};

/// How long the daemon polls for a new sample before it blocks on the wake event.
pub(crate) const SPIN_BEFORE_BLOCKING: Duration = Duration::from_millis(1);

/// How long the daemon blocks on the wake event when no forecast applies.
const BLOCK: Duration = Duration::from_millis(500);

/// Polling starts this long before the expected arrival (plus the gaps' disagreement).
pub(crate) const LEAD: Duration = Duration::from_millis(1);
/// Polling lasts this long after the expected arrival (plus the gaps' disagreement).
pub(crate) const LATE: Duration = Duration::from_millis(1);
/// The gaps' disagreement added to the window is capped here; two gaps further apart than
/// `MAX_JITTER` (or than 10 % of the gap) mean the client is not periodic: no forecast.
pub(crate) const MAX_JITTER: Duration = Duration::from_millis(4);
/// Gaps longer than this are not a period (a paused robot): no forecast.
pub(crate) const MAX_PERIOD: Duration = Duration::from_secs(2);

/// The arrival times of the last three states, and from them the next one's window.
#[derive(Debug, Clone, Default)]
pub(crate) struct ArrivalForecast {
    last: Option<Instant>,
    gaps: Option<(Duration, Option<Duration>)>,
}

impl ArrivalForecast {
    /// Records a state that arrived at `at`.
    pub(crate) fn observe(&mut self, at: Instant) {
        if let Some(last) = self.last {
            let gap = at.saturating_duration_since(last);
            self.gaps = Some((gap, self.gaps.map(|(g, _)| g)));
        }
        self.last = Some(at);
    }

    /// When to poll for the next state: `(from, until)` around `last + gap`, widened by the
    /// disagreement `j` of the last two gaps: `[due - LEAD - j, due + LATE + j]`. `None` unless
    /// the last two gaps agree within `min(10 % of the gap, MAX_JITTER)` and the gap is at most
    /// `MAX_PERIOD`, or once `now` is past the window.
    pub(crate) fn window(&self, now: Instant) -> Option<(Instant, Instant)> {
        let last = self.last?;
        let (gap, previous) = self.gaps?;
        let previous = previous?;
        let jitter = gap.abs_diff(previous);
        if gap.is_zero() || gap > MAX_PERIOD || jitter > MAX_JITTER || jitter > gap / 10 {
            return None;
        }
        let due = last + gap;
        let until = due + LATE + jitter;
        (now < until).then(|| (due.checked_sub(LEAD + jitter).unwrap_or(due).max(last), until))
    }
}

/// What a wait ended with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Woken {
    /// Serve what is pending (possibly nothing: the block timed out).
    Serve,
    /// SIGINT or SIGTERM: stop.
    Stop,
}

/// Paces the loop: waits for input between plans, the arrival forecast deciding how.
#[derive(Debug, Clone, Default)]
pub(crate) struct Pacer {
    forecast: ArrivalForecast,
}

impl Pacer {
    /// Records a state taken from the buffer at `at`.
    pub(crate) fn state_arrived(&mut self, at: Instant) {
        self.forecast.observe(at);
    }

    /// Waits until input is pending or the block times out, or a termination is requested.
    pub(crate) fn wait(&self, ports: &Ports) -> Result<Woken, WaitError> {
        // A termination request (SIGINT or SIGTERM) that arrived while the daemon spun or
        // solved: iceoryx2's signal flag, read (and consumed) under an uncontended lock, no
        // system call. Nothing else in this process reads it but the WaitSet, which returns
        // the request itself.
        if SignalHandler::termination_requested() {
            return Ok(Woken::Stop);
        }
        // A short spin before blocking: a robot in lockstep publishes its next state a few
        // hundred microseconds after its plan, and waking a blocked process costs more than
        // that spin (docs/latency.md). At 5 Hz the spin costs 0.5 % of a core. A sample found
        // here is served at once, with no system call on its way.
        let mut ready = poll_until(ports, Instant::now() + SPIN_BEFORE_BLOCKING);
        if !ready {
            ready = clear_and_look(ports)?;
        }
        if !ready {
            // A periodic robot: sleep until shortly before its next state is due, then poll
            // through the due time (the forecast; about 2 ms of polling per period).
            if let Some((from, until)) = self.forecast.window(Instant::now()) {
                match sleep_then_poll(ports, from, until)? {
                    Some(found) => ready = found,
                    None => return Ok(Woken::Stop),
                }
            }
        }
        if !ready && ports.stop_requested(BLOCK)? {
            return Ok(Woken::Stop);
        }
        Ok(Woken::Serve)
    }
}

/// Sleeps until `from`, then polls until `until`: whether input is pending, `None` on a
/// termination request.
fn sleep_then_poll(ports: &Ports, from: Instant, until: Instant) -> Result<Option<bool>, WaitError> {
    // Sleep until `from`. A wake-up before it is a sample (served at once) or a
    // notification whose sample was already served: then clear and sleep again,
    // so that polling starts only at `from`.
    let mut ready = false;
    while !ready && Instant::now() < from {
        if ports.stop_requested(from.saturating_duration_since(Instant::now()))? {
            return Ok(None);
        }
        ready = clear_and_look(ports)?;
    }
    if !ready {
        ready = poll_until(ports, until);
    }
    if !ready {
        ready = clear_and_look(ports)?;
    }
    Ok(Some(ready))
}

/// Polls until a sample is pending or `deadline`, giving the core to a runnable thread
/// between polls: a robot process woken by the plan just sent may have been placed on
/// this core, and would otherwise wait for the poll to end (evidence: docs/latency.md,
/// section "What the daemon does about it").
fn poll_until(ports: &Ports, deadline: Instant) -> bool {
    loop {
        if ports.pending() {
            return true;
        }
        if Instant::now() >= deadline {
            return false;
        }
        std::thread::yield_now();
    }
}

/// Clears the listener, then looks once more: a sample sent before the clearing is seen
/// here, one sent after it leaves a notification that ends the next wait at once. Done
/// only before a wait: while the daemon is served from polling, the listener stays
/// notified and the clients' notifications cost them an atomic operation, no system call.
fn clear_and_look(ports: &Ports) -> Result<bool, WaitError> {
    ports.clear_wake()?;
    Ok(ports.pending())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(v: u64) -> Duration {
        Duration::from_millis(v)
    }

    #[test]
    fn two_equal_gaps_give_a_window_around_the_next_arrival() {
        let t0 = Instant::now();
        let mut f = ArrivalForecast::default();
        f.observe(t0);
        assert_eq!(f.window(t0), None, "one arrival is no period");
        f.observe(t0 + ms(200));
        assert_eq!(f.window(t0 + ms(200)), None, "one gap is no period");
        f.observe(t0 + ms(400));
        let (from, until) = f.window(t0 + ms(401)).expect("periodic");
        assert_eq!(from, t0 + ms(600) - LEAD);
        assert_eq!(until, t0 + ms(600) + LATE);
        assert_eq!(f.window(t0 + ms(602)), None, "the window has passed");
    }

    #[test]
    fn jitter_widens_the_window_and_irregular_gaps_give_none() {
        let t0 = Instant::now();
        let mut f = ArrivalForecast::default();
        for t in [0, 200, 403] {
            f.observe(t0 + ms(t));
        }
        let (from, until) = f.window(t0 + ms(404)).expect("3 ms of jitter on 200 ms is periodic");
        assert_eq!(from, t0 + ms(606) - LEAD - ms(3));
        assert_eq!(until, t0 + ms(606) + LATE + ms(3));
        // A lockstep robot answering plans of varying solve times is not periodic.
        let mut g = ArrivalForecast::default();
        for t in [0, 7, 19] {
            g.observe(t0 + ms(t));
        }
        assert_eq!(g.window(t0 + ms(20)), None);
        // A robot that paused for longer than MAX_PERIOD.
        let mut h = ArrivalForecast::default();
        for t in [0, 3000, 6000] {
            h.observe(t0 + ms(t));
        }
        assert_eq!(h.window(t0 + ms(6001)), None);
    }
}
