//! Where domain types meet wire types, in one place: the mission's fit to the wire capacities,
//! the plan sample filled in place from an outcome, plan statuses to status codes and reasons,
//! wire weights to [`Weights`], scheme codes to [`Scheme`], wire obstacles to polygons, and the
//! control response.

use cldnav_schema::validate::{self, InputError, PolygonIssue};
use cldnav_schema::{
    write_text, ControlResponse, MotionWire, ObjectiveWire, ObstacleSample, PlanSample, PlanStatusCode, ProgressCode,
    SchemeCode, WeightsWire, DEADLINE_CUT_SHORT, DEADLINE_OVERRAN, MAX_HORIZON, MAX_SENSORS, TEXT_LEN,
};

use crate::model::geometry::{ConvexPolygon2, PolygonError, Vec2};
use crate::model::motion::ObstacleMotion;
use crate::planner::mission::Mission;
use crate::planner::progress::{Progress, ProgressKind};
use crate::planner::scheme::Scheme;
use crate::planner::settings::Weights;
use crate::planner::{DeadlineReport, PlanOutcome, PlanStatus};

/// A mission the wire format cannot carry.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CapacityError {
    /// The horizon exceeds [`MAX_HORIZON`].
    #[error("horizon {0} > {MAX_HORIZON}")]
    Horizon(usize),
    /// More sensors than [`MAX_SENSORS`].
    #[error("{0} sensors > {MAX_SENSORS}")]
    Sensors(usize),
}

/// Checks that every plan of `mission` fits a plan sample.
pub(crate) fn check_capacity(mission: &Mission) -> Result<(), CapacityError> {
    if mission.settings.horizon > MAX_HORIZON {
        return Err(CapacityError::Horizon(mission.settings.horizon));
    }
    if mission.sensors.len() > MAX_SENSORS {
        return Err(CapacityError::Sensors(mission.sensors.len()));
    }
    Ok(())
}

/// Everything written into a plan sample besides the outcome.
pub(crate) struct PlanHeader {
    /// When the answered state was taken from its buffer, ns since the Unix epoch.
    pub(crate) received_ns: u64,
    /// The daemon instance.
    pub(crate) epoch: u64,
    /// The plan's sequence number.
    pub(crate) sequence: u64,
    /// The answered state's epoch.
    pub(crate) state_epoch: u64,
    /// The answered state's sequence number.
    pub(crate) state_sequence: u64,
    /// The configuration version in force.
    pub(crate) config_version: u64,
}

/// The wire code of a progress state.
pub(crate) fn progress_code(p: &Progress) -> ProgressCode {
    match p.kind() {
        ProgressKind::Unknown => ProgressCode::Unknown,
        ProgressKind::Advancing => ProgressCode::Advancing,
        ProgressKind::Waiting => ProgressCode::Waiting,
        ProgressKind::Stalled => ProgressCode::Stalled,
        ProgressKind::AtGoal => ProgressCode::AtGoal,
    }
}

/// The motion a wire obstacle carries.
pub(crate) fn motion(m: &MotionWire) -> ObstacleMotion {
    ObstacleMotion { velocity: Vec2::new(m.vx, m.vy), yaw_rate: m.yaw_rate, growth: m.growth }
}

/// Writes `outcome` into a plan sample in place (no intermediate copy of the sample).
pub(crate) fn fill_plan(p: &mut PlanSample, h: &PlanHeader, code: PlanStatusCode, reason: &str, outcome: &PlanOutcome) {
    p.epoch = h.epoch;
    p.sequence = h.sequence;
    p.state_epoch = h.state_epoch;
    p.state_sequence = h.state_sequence;
    p.config_version = h.config_version;
    p.received_ns = h.received_ns;
    p.status = code as u8;
    p.progress = progress_code(&outcome.diagnostics.progress) as u8;
    p.reason_len = write_text(&mut p.reason, reason);
    let d = &outcome.diagnostics;
    p.solve_us = (d.solve_ms * 1e3) as u64;
    p.deadline = deadline_flags(&d.deadline);
    p.mm_iterations = d.iterations.len() as u32;
    let o = &d.objective;
    p.objective = ObjectiveWire {
        c0: o.c0,
        c1: o.c1,
        c2: o.c2,
        c3: o.c3,
        speed: o.speed,
        smoothness: o.smoothness,
        total: o.total,
    };
    let plan = &outcome.plan;
    p.horizon = plan.controls.len() as u32;
    p.sensors = plan.rates.len() as u32;
    for (dst, src) in p.states.iter_mut().zip(&plan.states) {
        *dst = *src;
    }
    for (dst, src) in p.controls.iter_mut().zip(&plan.controls) {
        *dst = *src;
    }
    for (dst, src) in p.clearance.iter_mut().zip(&plan.clearance) {
        *dst = *src;
    }
    for (dst, src) in p.rates.iter_mut().zip(&plan.rates) {
        for (d, s) in dst.iter_mut().zip(src) {
            *d = *s;
        }
    }
}

/// The wire code of a planner status (`StaleInput` is the service's own and has no planner
/// status).
pub(crate) fn status_code(s: &PlanStatus) -> PlanStatusCode {
    match s {
        PlanStatus::Ok => PlanStatusCode::Ok,
        PlanStatus::Degraded => PlanStatusCode::Degraded,
        PlanStatus::Infeasible => PlanStatusCode::Infeasible,
        PlanStatus::Unsafe => PlanStatusCode::Unsafe,
        PlanStatus::InCollision => PlanStatusCode::InCollision,
        PlanStatus::BadInput(_) => PlanStatusCode::BadInput,
        PlanStatus::Stalled(_) => PlanStatusCode::Stalled,
        PlanStatus::Escape(_) => PlanStatusCode::Escape,
    }
}

/// The reason text a plan with status `s` carries, given what the deadline did (`deadline` for a
/// plan the deadline cut short; empty for `Ok` and for `Degraded` by the iteration cap).
pub(crate) fn status_reason(s: &PlanStatus, deadline: &DeadlineReport) -> String {
    let cut = if deadline.cut_short { "deadline" } else { "" };
    match s {
        PlanStatus::BadInput(r) | PlanStatus::Stalled(r) | PlanStatus::Escape(r) => r.clone(),
        PlanStatus::Unsafe if deadline.cut_short => "deadline: plan failed verification; braking plan".to_string(),
        PlanStatus::Unsafe => "plan failed verification; braking plan".to_string(),
        PlanStatus::Infeasible => "no convex program could be solved; braking plan".to_string(),
        PlanStatus::InCollision => "the robot overlaps an obstacle; recovery plan".to_string(),
        PlanStatus::Degraded => cut.to_string(),
        PlanStatus::Ok => String::new(),
    }
}

/// The plan sample's `deadline` byte: [`DEADLINE_CUT_SHORT`] and [`DEADLINE_OVERRAN`] as they
/// apply.
fn deadline_flags(d: &DeadlineReport) -> u8 {
    (u8::from(d.cut_short) * DEADLINE_CUT_SHORT) | (u8::from(d.overran) * DEADLINE_OVERRAN)
}

/// The planner's weights from their wire form (not yet validated).
pub(crate) fn weights(w: &WeightsWire) -> Weights {
    Weights {
        tracking: w.tracking,
        heading: w.heading,
        speed: w.speed,
        smoothness: w.smoothness,
        rate: w.rate,
        learning: w.learning,
        safety: w.safety,
    }
}

/// The planner's scheme of a wire scheme code.
pub(crate) fn scheme(code: SchemeCode) -> Scheme {
    match code {
        SchemeCode::PmmCommu => Scheme::PmmCommu,
        SchemeCode::Obca => Scheme::Obca,
        SchemeCode::Rda => Scheme::Rda,
        SchemeCode::RdaCommu => Scheme::RdaCommu,
        SchemeCode::Cld => Scheme::Cld,
    }
}

/// Validates an obstacle sample and converts its polygons. The polygon type runs the wire's own
/// check (`check_convex`), so what validation passed it builds; should it refuse one all the
/// same, its refusal is reported as it is, with its vertex.
pub(crate) fn polygons(sample: &ObstacleSample) -> Result<Vec<ConvexPolygon2>, InputError> {
    validate::obstacles(sample)?;
    sample
        .used()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let v: Vec<Vec2> = p.used().iter().map(|v| Vec2::new(v[0], v[1])).collect();
            ConvexPolygon2::new(&v).map_err(|e| {
                let issue = match e {
                    PolygonError::NotConvex(j) => PolygonIssue::NotConvex(j),
                    PolygonError::Degenerate(j) | PolygonError::NotFinite(j) => PolygonIssue::Degenerate(j),
                    PolygonError::TooFewVertices(_) => PolygonIssue::Degenerate(0),
                };
                InputError::BadPolygon { obstacle: i, issue }
            })
        })
        .collect()
}

/// The answer to a control request: `accepted` or not, the configuration version now in force
/// and what was applied or why it was refused.
pub(crate) fn control_response(accepted: bool, config_version: u64, message: &str) -> ControlResponse {
    let mut response = ControlResponse {
        accepted: u8::from(accepted),
        reserved: [0; 3],
        message_len: 0,
        config_version,
        message: [0; TEXT_LEN],
    };
    response.message_len = write_text(&mut response.message, message);
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The planner's copies of the wire's capacities (the planner does not import the schema).
    #[test]
    fn the_planners_limits_are_the_wires_capacities() {
        use crate::planner::limits;
        assert_eq!(limits::COORDINATE, cldnav_schema::capacity::MAX_COORDINATE);
        assert_eq!(limits::PAIRS_PER_STEP, cldnav_schema::capacity::MAX_OBSTACLES);
    }

    #[test]
    fn scheme_codes_keep_their_bytes() {
        for (i, expected) in Scheme::ALL.into_iter().enumerate() {
            let code = SchemeCode::from_u8(i as u8).expect("a known code");
            assert_eq!(scheme(code), expected, "byte {i}");
        }
        assert_eq!(SchemeCode::from_u8(Scheme::ALL.len() as u8), None);
    }

    #[test]
    fn statuses_map_to_their_codes_and_reasons() {
        assert_eq!(status_code(&PlanStatus::Ok), PlanStatusCode::Ok);
        assert_eq!(status_code(&PlanStatus::BadInput("x".into())), PlanStatusCode::BadInput);
        let none = DeadlineReport::default();
        let cut = DeadlineReport { cut_short: true, ..none };
        assert_eq!(status_reason(&PlanStatus::BadInput("x".into()), &none), "x");
        assert_eq!(status_reason(&PlanStatus::Degraded, &none), "");
        assert_eq!(status_reason(&PlanStatus::Degraded, &cut), "deadline");
        assert!(status_reason(&PlanStatus::Unsafe, &cut).starts_with("deadline: "));
        assert_eq!(deadline_flags(&DeadlineReport { overran: true, ..cut }), DEADLINE_CUT_SHORT | DEADLINE_OVERRAN);
        let stalled = PlanStatus::Stalled("no progress towards the goal: blocked by obstacle 2".into());
        assert_eq!(status_code(&stalled), PlanStatusCode::Stalled);
        assert_eq!(PlanStatusCode::Stalled as u8, 7);
        assert_eq!(status_reason(&stalled, &none), "no progress towards the goal: blocked by obstacle 2");
    }

    #[test]
    fn a_stalled_plan_carries_its_code_reason_progress_and_the_plan() {
        use crate::planner::progress::{Progress, StallCause};
        use crate::planner::{Diagnostics, Plan};
        use cldnav_schema::ProgressCode;
        use iceoryx2::prelude::PlacementDefault;
        let cause = StallCause::Blocked { obstacle: 2, clearance_m: 0.11 };
        let status = PlanStatus::Stalled(format!("no progress towards the goal: {cause}"));
        let plan = Plan {
            states: vec![[1.0, 2.0, 0.0], [1.0, 2.0, 0.0]],
            controls: vec![[0.0, 0.0]],
            clearance: vec![0.11],
            rates: Vec::new(),
        };
        let diagnostics = Diagnostics { progress: Progress::Stalled { cause }, ..Default::default() };
        let outcome = PlanOutcome { status, plan, diagnostics };
        let mut sample = std::mem::MaybeUninit::<PlanSample>::uninit();
        // SAFETY: `placement_default` writes every field of the sample it is given.
        let sample = unsafe {
            PlanSample::placement_default(sample.as_mut_ptr());
            sample.assume_init_mut()
        };
        let header =
            PlanHeader { received_ns: 1, epoch: 2, sequence: 3, state_epoch: 4, state_sequence: 5, config_version: 6 };
        let reason = status_reason(&outcome.status, &outcome.diagnostics.deadline);
        fill_plan(sample, &header, status_code(&outcome.status), &reason, &outcome);
        assert_eq!(sample.status_code(), Some(PlanStatusCode::Stalled));
        assert_eq!(sample.progress_code(), Some(ProgressCode::Stalled));
        assert_eq!(sample.reason(), "no progress towards the goal: blocked by obstacle 2 at clearance 0.11 m");
        assert_eq!(sample.horizon, 1);
        assert_eq!(sample.clearance(), &[0.11]);
    }
}
