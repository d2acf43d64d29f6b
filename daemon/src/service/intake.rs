//! The daemon's input: the newest obstacle sample and the newest state from their buffers
//! (older samples are dropped: the daemon never works through a backlog), validated and
//! converted to domain types; a state or an obstacle sample stamped too long ago or too far
//! ahead is refused. Every refusal carries the status code and the reason it is answered with.

use std::time::{Duration, Instant};

use cldnav_schema::validate;
use cldnav_schema::{now_ns, ObstacleSample, PlanStatusCode, StateSample};

use super::pacing::Pacer;
use super::ports::{Ports, ReceiveError};
use super::robot_binding::Binding;
use super::wire;
use crate::model::geometry::ConvexPolygon2;
use crate::model::motion::ObstacleMotion;
use crate::planner::{Diagnostics, Plan, PlanOutcome, PlanStatus};

/// How far ahead of the daemon's clock a state's stamp may be: a simulated robot (the demo's
/// `--fast` mode) runs ahead of the wall clock; a stamp further ahead is refused as bad input.
pub(crate) const FUTURE_TOLERANCE: Duration = Duration::from_secs(3600);

/// Input refused before planning: the status it is answered with and why.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Refusal {
    /// `BadInput` or `StaleInput`.
    pub(crate) code: PlanStatusCode,
    /// What was wrong, for the plan's reason and the log.
    pub(crate) reason: String,
}

impl Refusal {
    /// The outcome a refusal is answered and traced with: `BadInput` with the reason, an empty
    /// plan, no diagnostics.
    pub(crate) fn outcome(&self) -> PlanOutcome {
        PlanOutcome {
            status: PlanStatus::BadInput(self.reason.clone()),
            plan: Plan::default(),
            diagnostics: Diagnostics::default(),
        }
    }
}

/// A state taken from the buffer.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Taken {
    /// The sample.
    pub(crate) sample: StateSample,
    /// When it was taken, ns since the Unix epoch.
    pub(crate) received_ns: u64,
}

/// What the state buffer held.
#[derive(Debug)]
pub(crate) enum StateIntake {
    /// No new state.
    Nothing,
    /// A state to plan from.
    Accepted(Taken),
    /// A state answered with a refusal.
    Refused(Taken, Refusal),
}

/// What the obstacle buffer held.
#[derive(Debug)]
pub(crate) enum ObstacleIntake {
    /// No new obstacle sample.
    Nothing,
    /// The obstacles now in force.
    Accepted(ObstacleSet),
    /// An obstacle sample answered with a refusal (the obstacles in force stay).
    Refused(Refusal),
}

/// An accepted obstacle sample: its polygons, their motions (empty when every obstacle is static
/// and certain: a static world costs nothing extra) and its stamp.
#[derive(Debug, Clone)]
pub(crate) struct ObstacleSet {
    /// The polygons.
    pub(crate) polygons: Vec<ConvexPolygon2>,
    /// Their motions, one per polygon, or empty.
    pub(crate) motions: Vec<ObstacleMotion>,
    /// The sample's stamp, ns since the Unix epoch.
    pub(crate) stamp_ns: u64,
}

/// Takes the newest obstacle sample, validated and converted to polygons, its stamp checked
/// like a state's (not older than `stale_after`, not more than [`FUTURE_TOLERANCE`] ahead).
pub(crate) fn take_obstacles(
    ports: &Ports,
    perception: &mut Binding,
    stale_after: Duration,
) -> Result<ObstacleIntake, ReceiveError> {
    let Some(sample) = ports.newest_obstacles(perception, stale_after)? else { return Ok(ObstacleIntake::Nothing) };
    Ok(match obstacles(&sample, stale_after) {
        Ok(set) => ObstacleIntake::Accepted(set),
        Err(refusal) => ObstacleIntake::Refused(refusal),
    })
}

/// Takes the newest state: its arrival goes to the pacer's forecast, its receipt is stamped,
/// then it is validated and its stamp checked against `stale_after` and [`FUTURE_TOLERANCE`].
pub(crate) fn take_state(
    ports: &Ports,
    robot: &mut Binding,
    pacer: &mut Pacer,
    stale_after: Duration,
) -> Result<StateIntake, ReceiveError> {
    let Some(sample) = ports.newest_state(robot, stale_after)? else { return Ok(StateIntake::Nothing) };
    pacer.state_arrived(Instant::now());
    let taken = Taken { sample, received_ns: now_ns() };
    Ok(match state(&sample, stale_after) {
        Ok(()) => StateIntake::Accepted(taken),
        Err(refusal) => StateIntake::Refused(taken, refusal),
    })
}

/// An obstacle sample's polygons, or why the sample is refused: bad polygons (`BadInput`),
/// older than `stale_after` (`StaleInput`: the world may have changed since), stamped more
/// than [`FUTURE_TOLERANCE`] ahead (`BadInput`).
fn obstacles(sample: &ObstacleSample, stale_after: Duration) -> Result<ObstacleSet, Refusal> {
    let polygons = wire::polygons(sample).map_err(|e| Refusal {
        code: PlanStatusCode::BadInput,
        reason: format!("obstacle sample {} refused: {e}", sample.sequence),
    })?;
    stamp("obstacle sample", sample.sequence, sample.stamp_ns, stale_after)?;
    let motions: Vec<ObstacleMotion> = sample.used().iter().map(|p| wire::motion(&p.motion)).collect();
    let motions = if motions.iter().all(ObstacleMotion::is_static) { Vec::new() } else { motions };
    Ok(ObstacleSet { polygons, motions, stamp_ns: sample.stamp_ns })
}

/// Checks a sample's stamp against the daemon's clock: not older than `stale_after`
/// (`StaleInput`), not more than [`FUTURE_TOLERANCE`] ahead (`BadInput`).
fn stamp(what: &str, sequence: u64, stamp_ns: u64, stale_after: Duration) -> Result<(), Refusal> {
    let now = now_ns();
    let limit = u64::try_from(stale_after.as_nanos()).unwrap_or(u64::MAX);
    let future = u64::try_from(FUTURE_TOLERANCE.as_nanos()).unwrap_or(u64::MAX);
    if now.saturating_sub(stamp_ns) > limit {
        Err(Refusal {
            code: PlanStatusCode::StaleInput,
            reason: format!("{what} {sequence} is {:.3} s old", now.saturating_sub(stamp_ns) as f64 * 1e-9),
        })
    } else if stamp_ns.saturating_sub(now) > future {
        Err(Refusal {
            code: PlanStatusCode::BadInput,
            reason: format!(
                "{what} {sequence} is stamped {:.3} s in the future",
                stamp_ns.saturating_sub(now) as f64 * 1e-9
            ),
        })
    } else {
        Ok(())
    }
}

/// Checks a state: finite numbers within range, not older than `stale_after` (`StaleInput`),
/// not stamped more than [`FUTURE_TOLERANCE`] ahead (`BadInput`).
fn state(state: &StateSample, stale_after: Duration) -> Result<(), Refusal> {
    if let Err(e) = validate::state(state) {
        return Err(Refusal {
            code: PlanStatusCode::BadInput,
            reason: format!("state sample {} refused: {e}", state.sequence),
        });
    }
    stamp("state sample", state.sequence, state.stamp_ns, stale_after)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(stamp_ns: u64) -> StateSample {
        StateSample { sequence: 7, stamp_ns, ..StateSample::default() }
    }

    #[test]
    fn states_are_refused_when_bad_stale_or_from_the_future() {
        let second = Duration::from_secs(1);
        assert_eq!(state(&at(now_ns()), second), Ok(()));

        let mut bad = at(now_ns());
        bad.pose[0] = f64::NAN;
        let refusal = state(&bad, second).unwrap_err();
        assert_eq!(refusal.code, PlanStatusCode::BadInput);
        assert!(refusal.reason.starts_with("state sample 7 refused: "), "{}", refusal.reason);

        let refusal = state(&at(now_ns() - 2_000_000_000), second).unwrap_err();
        assert_eq!(refusal.code, PlanStatusCode::StaleInput);
        assert!(refusal.reason.ends_with(" s old"), "{}", refusal.reason);

        let ahead = FUTURE_TOLERANCE.as_nanos() as u64 + 60_000_000_000;
        let refusal = state(&at(now_ns() + ahead), second).unwrap_err();
        assert_eq!(refusal.code, PlanStatusCode::BadInput);
        assert!(refusal.reason.ends_with(" s in the future"), "{}", refusal.reason);
    }

    fn obstacles_at(stamp_ns: u64) -> Box<ObstacleSample> {
        let mut b = Box::<std::mem::MaybeUninit<ObstacleSample>>::new_uninit();
        // SAFETY: placement_default initialises every field of the uninitialised allocation.
        let mut o = unsafe {
            <ObstacleSample as iceoryx2::prelude::PlacementDefault>::placement_default(b.as_mut_ptr().cast());
            b.assume_init().assume_init()
        };
        o.sequence = 4;
        o.stamp_ns = stamp_ns;
        o.fill(&[vec![[3.0, 4.0], [4.0, 4.0], [4.0, 5.0], [3.0, 5.0]]]).unwrap();
        o
    }

    #[test]
    fn obstacle_stamps_are_checked_like_a_states() {
        let second = Duration::from_secs(1);
        assert_eq!(obstacles(&obstacles_at(now_ns()), second).map(|s| s.polygons.len()), Ok(1));

        let refusal = obstacles(&obstacles_at(now_ns() - 3_600_000_000_000), second).unwrap_err();
        assert_eq!(refusal.code, PlanStatusCode::StaleInput);
        assert!(refusal.reason.starts_with("obstacle sample 4 is 36"), "{}", refusal.reason);
        assert!(refusal.reason.ends_with(" s old"), "{}", refusal.reason);
        let refusal = obstacles(&obstacles_at(0), second).unwrap_err();
        assert_eq!(refusal.code, PlanStatusCode::StaleInput, "never stamped");

        let ahead = FUTURE_TOLERANCE.as_nanos() as u64 + 60_000_000_000;
        let refusal = obstacles(&obstacles_at(now_ns() + ahead), second).unwrap_err();
        assert_eq!(refusal.code, PlanStatusCode::BadInput);
        assert!(refusal.reason.ends_with(" s in the future"), "{}", refusal.reason);
        let refusal = obstacles(&obstacles_at(u64::MAX), second).unwrap_err();
        assert_eq!(refusal.code, PlanStatusCode::BadInput);

        let mut bad = obstacles_at(now_ns());
        bad.polygons[0].vertices[2] = [f64::NAN, 0.0];
        let refusal = obstacles(&bad, second).unwrap_err();
        assert_eq!(refusal.code, PlanStatusCode::BadInput);
        assert!(refusal.reason.starts_with("obstacle sample 4 refused: "), "{}", refusal.reason);
    }
}
