//! When the next state is due. Robots publish their state periodically; once the daemon has
//! seen two equal gaps between states it expects the next one a gap after the last, blocks until
//! shortly before that and polls through it, so that a state arriving on time finds the daemon
//! awake instead of paying a blocked process's wake-up (100-150 us on the 2-core virtual
//! machines we measure on, against a few microseconds when polled).

use std::time::{Duration, Instant};

/// Polling starts this long before the expected arrival (plus the gaps' disagreement).
pub const LEAD: Duration = Duration::from_millis(1);
/// Polling lasts this long after the expected arrival (plus the gaps' disagreement).
pub const LATE: Duration = Duration::from_millis(1);
/// The gaps' disagreement added to the window is capped here; two gaps further apart than
/// `MAX_JITTER` (or than 10 % of the gap) mean the client is not periodic: no forecast.
pub const MAX_JITTER: Duration = Duration::from_millis(4);
/// Gaps longer than this are not a period (a paused robot): no forecast.
pub const MAX_PERIOD: Duration = Duration::from_secs(2);

/// The arrival times of the last three states, and from them the next one's window.
#[derive(Debug, Clone, Default)]
pub struct ArrivalForecast {
    last: Option<Instant>,
    gaps: Option<(Duration, Option<Duration>)>,
}

impl ArrivalForecast {
    /// Records a state that arrived at `at`.
    pub fn observe(&mut self, at: Instant) {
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
    pub fn window(&self, now: Instant) -> Option<(Instant, Instant)> {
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
