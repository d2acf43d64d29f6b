//! The latency the bridge adds: from the arrival at the bridge's DDS reader of the odometry a
//! state was made of to publishing the first cmd_vel of the plan that answers it, less the
//! daemon's solve. It covers the wait until the bridge's loop takes the message, the bridge's
//! own work, both iceoryx2 hops and the daemon's processing besides the solve; not the DDS
//! transport on either side (the robot's stack and the network own those).

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use ros2_client::MessageInfo;

/// Samples kept: the newest 1000 plans.
const KEPT: usize = 1000;

/// One state's way through the bridge and the daemon, on the monotonic clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Timeline {
    /// Its odometry reached the DDS reader ([`arrival`]).
    pub arrived: Instant,
    /// The state went to the daemon.
    pub state_sent: Instant,
    /// The plan answering it was taken from the daemon.
    pub plan_taken: Instant,
    /// The daemon's solve of it, microseconds.
    pub solve_us: u64,
}

/// The parts of one sample, microseconds: odometry to state, the daemon less its solve (both
/// iceoryx2 hops, its wake-up and processing), plan to cmd_vel, and their sum.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    parts: [f64; 3],
    total: f64,
}

/// What a quantile is taken of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// Odometry's arrival to cmd_vel, less the solve.
    Total,
    /// Odometry's arrival to the state sent (the wait for the loop to take it, the obstacle set
    /// sent before it).
    ToState,
    /// State sent to plan taken, less the solve.
    Daemon,
    /// Plan taken to cmd_vel sent.
    ToCommand,
}

/// The newest samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AddedLatency {
    samples: VecDeque<Sample>,
}

fn us(from: Instant, to: Instant) -> f64 {
    to.saturating_duration_since(from).as_secs_f64() * 1e6
}

impl AddedLatency {
    /// One plan: its state's `timeline`, its first cmd_vel sent at `cmd_sent`.
    pub fn record(&mut self, t: Timeline, cmd_sent: Instant) {
        if self.samples.len() == KEPT {
            self.samples.pop_front();
        }
        let daemon = (us(t.state_sent, t.plan_taken) - t.solve_us as f64).max(0.0);
        let parts = [us(t.arrived, t.state_sent), daemon, us(t.plan_taken, cmd_sent)];
        self.samples.push_back(Sample { parts, total: parts.iter().sum() });
    }

    /// Samples held.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// The `q` quantile (0 to 1, nearest rank) of `part`, microseconds; `None` without samples.
    pub fn quantile(&self, part: Part, q: f64) -> Option<f64> {
        let mut v: Vec<f64> = self
            .samples
            .iter()
            .map(|s| match part {
                Part::Total => s.total,
                Part::ToState => s.parts[0],
                Part::Daemon => s.parts[1],
                Part::ToCommand => s.parts[2],
            })
            .collect();
        v.sort_by(f64::total_cmp);
        let last = v.len().checked_sub(1)?;
        v.get(((q.clamp(0.0, 1.0) * last as f64).round() as usize).min(last)).copied()
    }
}

/// When a message reached the DDS reader, on the monotonic clock: RustDDS stamps each sample
/// with the wall-clock time it arrived; the take time `taken` where there is no such stamp or it
/// lies ahead of `now_ns` (the wall clock at `taken`).
pub fn arrival(info: &MessageInfo, taken: Instant, now_ns: u64) -> Instant {
    let received = info.received_timestamp().and_then(|t| u64::try_from(t.to_nanos()).ok());
    match received.and_then(|r| now_ns.checked_sub(r)) {
        Some(waited) => taken.checked_sub(Duration::from_nanos(waited)).unwrap_or(taken),
        None => taken,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_solve_is_taken_off_the_daemon_part_and_quantiles_are_nearest_rank() {
        let mut l = AddedLatency::default();
        assert_eq!(l.quantile(Part::Total, 0.5), None);
        let t0 = Instant::now();
        let at = |us: u64| t0 + Duration::from_micros(us);
        for k in 1..=101u64 {
            // 100 us to the state, a 5000 us solve and k us of daemon, 20 us to cmd_vel.
            let t = Timeline { arrived: t0, state_sent: at(100), plan_taken: at(5100 + k), solve_us: 5000 };
            l.record(t, at(5120 + k));
        }
        let near = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-6);
        assert!(near(l.quantile(Part::Total, 0.5), 171.0));
        assert!(near(l.quantile(Part::Daemon, 0.99), 100.0));
        assert!(near(l.quantile(Part::ToState, 1.0), 100.0));
        assert!(near(l.quantile(Part::ToCommand, 0.0), 20.0));
        assert!(near(l.quantile(Part::Total, 1.0), 221.0));
    }

    #[test]
    fn a_daemon_faster_than_its_solve_counts_zero_not_less() {
        let mut l = AddedLatency::default();
        let t0 = Instant::now();
        let t = Timeline { arrived: t0, state_sent: t0, plan_taken: t0 + Duration::from_micros(10), solve_us: 50 };
        l.record(t, t0 + Duration::from_micros(10));
        assert_eq!(l.quantile(Part::Daemon, 0.5), Some(0.0));
    }
}
