//! The daemon: the planner served over iceoryx2 shared memory.
//!
//! Loop: block on the wake event (clients notify after every send; a WaitSet, no busy loop),
//! answer control requests, take the newest obstacles and the newest state (older samples in
//! the buffers are dropped: the daemon never works through a backlog), validate them, plan,
//! write the plan in place into a loaned sample, publish, notify, hand the solve to the
//! observer (the trace writer). Bad input never crashes it: it answers with a `BadInput` plan
//! and serves the next sample.

pub mod arrival;
pub mod control;

use std::time::{Duration, Instant};

use arrival::ArrivalForecast;

use cldnav_schema::services::{self, Service};
use cldnav_schema::validate::{self, InputError};
use cldnav_schema::{
    now_ns, write_text, ControlResponse, PlanSample, PlanStatusCode, StateSample, MAX_HORIZON, MAX_SENSORS,
};
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use iceoryx2_bb_posix::signal::SignalHandler;
use tracing::{debug_span, info, warn};

use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::model::learning::{credit_step, DataLedger};
use crate::planner::mission::Mission;
use crate::planner::{PlanOutcome, PlanStatus, Planner, RobotState, Snapshot, WarmStart};
pub use crate::trace::SolveEvent;

/// How long the daemon polls for a new sample before it blocks on the wake event.
pub const SPIN_BEFORE_BLOCKING: Duration = Duration::from_millis(1);

/// How far ahead of the daemon's clock a state's stamp may be: a simulated robot (the demo's
/// `--fast` mode) runs ahead of the wall clock; a stamp further ahead is refused as bad input.
pub const FUTURE_TOLERANCE: Duration = Duration::from_secs(3600);

/// The default service prefix.
pub const DEFAULT_PREFIX: &str = cldnav_schema::DEFAULT_PREFIX;

/// Settings of the daemon.
#[derive(Debug, Clone, PartialEq)]
pub struct DaemonSettings {
    /// Service prefix (default "cldnav").
    pub prefix: String,
    /// A state older than this when the daemon takes it is answered with `StaleInput`
    /// (default 1 s).
    pub stale_after: Duration,
    /// Where every conic program the planner solves is written (Clarabel's JSON), if anywhere
    /// (default none; the binary sets it from `CLDNAV_DUMP_PROGRAMS`).
    pub program_dump: Option<std::path::PathBuf>,
}

impl Default for DaemonSettings {
    fn default() -> Self {
        Self {
            prefix: cldnav_schema::DEFAULT_PREFIX.to_string(),
            stale_after: Duration::from_secs(1),
            program_dump: None,
        }
    }
}

/// Why the daemon could not start or stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The mission exceeds a wire capacity.
    #[error("the mission does not fit the wire format: {0}")]
    Capacity(String),
    /// iceoryx2 failed.
    #[error("iceoryx2: {0}")]
    Transport(String),
    /// A service could not be opened.
    #[error(transparent)]
    Service(#[from] services::OpenServiceError),
}

fn transport(what: &str, e: impl std::fmt::Debug) -> DaemonError {
    DaemonError::Transport(format!("{what}: {e:?}"))
}

/// Removes the shared-memory resources of dead iceoryx2 nodes (for example a daemon killed with
/// SIGKILL); returns how many nodes were cleaned.
pub fn clean_dead_nodes() -> usize {
    let mut cleaned = 0;
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::<ipc::Service>::Dead(view) = state {
            if view.try_remove_stale_resources().is_ok() {
                cleaned += 1;
            }
        }
        CallbackProgression::Continue
    });
    cleaned
}

/// Waits on the wake event up to `timeout`; true on SIGINT or SIGTERM.
fn stop_requested(waitset: &WaitSet<ipc::Service>, timeout: Duration) -> Result<bool, DaemonError> {
    match waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout) {
        Ok(WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt) => Ok(true),
        Ok(_) => Ok(false),
        Err(e) => Err(transport("waitset", e)),
    }
}

fn status_code(s: &PlanStatus) -> PlanStatusCode {
    match s {
        PlanStatus::Ok => PlanStatusCode::Ok,
        PlanStatus::Degraded => PlanStatusCode::Degraded,
        PlanStatus::Infeasible => PlanStatusCode::Infeasible,
        PlanStatus::Unsafe => PlanStatusCode::Unsafe,
        PlanStatus::BadInput(_) => PlanStatusCode::BadInput,
    }
}

/// Everything written into a plan sample besides the outcome.
struct PlanHeader {
    received_ns: u64,
    epoch: u64,
    sequence: u64,
    state_epoch: u64,
    state_sequence: u64,
    config_version: u64,
}

/// Writes `outcome` into a plan sample in place (no intermediate copy of the sample).
fn fill_plan(p: &mut PlanSample, h: &PlanHeader, code: PlanStatusCode, reason: &str, outcome: &PlanOutcome) {
    p.epoch = h.epoch;
    p.sequence = h.sequence;
    p.state_epoch = h.state_epoch;
    p.state_sequence = h.state_sequence;
    p.config_version = h.config_version;
    p.received_ns = h.received_ns;
    p.status = code as u8;
    p.reason_len = write_text(&mut p.reason, reason);
    let d = &outcome.diagnostics;
    p.solve_us = (d.solve_ms * 1e3) as u64;
    p.mm_iterations = d.iterations.len() as u32;
    let o = &d.objective;
    p.objective = cldnav_schema::ObjectiveWire {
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

fn refused(reason: String) -> PlanOutcome {
    PlanOutcome {
        status: PlanStatus::BadInput(reason),
        plan: crate::planner::Plan::default(),
        diagnostics: crate::planner::Diagnostics::default(),
    }
}

/// Runs the daemon until SIGINT or SIGTERM: serves `mission` from `initial_obstacles` (used until
/// a perception client publishes obstacles), calling `observe` after every published plan.
pub fn run(
    mut mission: Mission,
    initial_obstacles: Vec<ConvexPolygon2>,
    settings: &DaemonSettings,
    mut observe: impl FnMut(&SolveEvent<'_>),
) -> Result<(), DaemonError> {
    if mission.settings.horizon > MAX_HORIZON {
        return Err(DaemonError::Capacity(format!("horizon {} > {MAX_HORIZON}", mission.settings.horizon)));
    }
    if mission.sensors.len() > MAX_SENSORS {
        return Err(DaemonError::Capacity(format!("{} sensors > {MAX_SENSORS}", mission.sensors.len())));
    }
    let cleaned = clean_dead_nodes();
    if cleaned > 0 {
        info!(cleaned, "removed resources of dead iceoryx2 nodes");
    }
    let prefix = settings.prefix.as_str();
    let node = NodeBuilder::new().create::<ipc::Service>().map_err(|e| transport("node", e))?;
    let states = services::state(&node, prefix)?.subscriber_builder().create().map_err(|e| transport("state", e))?;
    let obstacle_sub =
        services::obstacles(&node, prefix)?.subscriber_builder().create().map_err(|e| transport("obstacles", e))?;
    let plans = services::plan(&node, prefix)?.publisher_builder().create().map_err(|e| transport("plan", e))?;
    let server = services::control(&node, prefix)?.server_builder().create().map_err(|e| transport("control", e))?;
    let wake =
        services::event(&node, prefix, Service::Wake)?.listener_builder().create().map_err(|e| transport("wake", e))?;
    let plan_ready = services::event(&node, prefix, Service::PlanReady)?
        .notifier_builder()
        .create()
        .map_err(|e| transport("plan-ready", e))?;
    let waitset = WaitSetBuilder::new().create::<ipc::Service>().map_err(|e| transport("waitset", e))?;
    let _guard = waitset.attach_notification(&wake).map_err(|e| transport("waitset attach", e))?;
    info!(prefix, horizon = mission.settings.horizon, scheme = %mission.scheme, "cldnav daemon serving");

    let epoch = now_ns();
    let mut plan_sequence = 0u64;
    let mut config_version = 1u64;
    let mut obstacles = initial_obstacles;
    let mut planner = Planner::new();
    planner.set_program_dump(settings.program_dump.clone());
    let mut warm = WarmStart::default();
    let mut ledger = DataLedger::new(mission.sensors.len(), mission.models.len());
    let mut last_state: Option<StateSample> = None;

    let mut publish = |outcome: &PlanOutcome,
                       code: PlanStatusCode,
                       reason: &str,
                       state: &StateSample,
                       config_version: u64,
                       received_ns: u64|
     -> Result<u64, DaemonError> {
        plan_sequence += 1;
        let mut loan = plans.loan_uninit().map_err(|e| transport("plan loan", e))?;
        // SAFETY: placement_default initialises every field of the loaned sample in place.
        let mut sample = unsafe {
            PlanSample::placement_default(loan.payload_mut().as_mut_ptr());
            loan.assume_init()
        };
        let header = PlanHeader {
            received_ns,
            epoch,
            sequence: plan_sequence,
            state_epoch: state.epoch,
            state_sequence: state.sequence,
            config_version,
        };
        fill_plan(sample.payload_mut(), &header, code, reason, outcome);
        sample.payload_mut().stamp_ns = now_ns();
        sample.send().map_err(|e| transport("plan send", e))?;
        plan_ready.notify().map_err(|e| transport("plan-ready notify", e))?;
        Ok(plan_sequence)
    };

    // Answers refused input: a plan carrying `code` and the reason (no states), published and
    // handed to the observer like any other. A macro rather than a closure: it borrows the
    // mission and the ledger only while it runs, and the loop mutates them between uses.
    macro_rules! refuse {
        ($code:expr, $reason:expr, $answered:expr, $received_ns:expr) => {{
            let reason: String = $reason;
            warn!(%reason, "refused input");
            let answered: StateSample = $answered;
            let outcome = refused(reason.clone());
            let seq = publish(&outcome, $code, &reason, &answered, config_version, $received_ns)?;
            observe(&SolveEvent {
                state: None,
                obstacles: &obstacles,
                mission: &mission,
                config_version,
                ledger: &ledger,
                warm: warm.state(),
                outcome: &outcome,
                plan_sequence: seq,
                state_sequence: answered.sequence,
            });
        }};
    }

    let mut forecast = ArrivalForecast::default();
    loop {
        // A termination request (SIGINT or SIGTERM) that arrived while the daemon spun or
        // solved: iceoryx2's signal flag, read (and consumed) under an uncontended lock, no
        // system call. Nothing else in this process reads it but the WaitSet, which returns
        // the request itself.
        if SignalHandler::termination_requested() {
            break;
        }
        let pending = || {
            states.has_samples().unwrap_or(false)
                || obstacle_sub.has_samples().unwrap_or(false)
                || server.has_requests().unwrap_or(false)
        };
        // Polls until a sample is pending or `deadline`, giving the core to a runnable thread
        // between polls: a robot process woken by the plan just sent may have been placed on
        // this core, and would otherwise wait for the poll to end (measured: ~1 ms deliveries in
        // 40 % of paced demo steps before the yield).
        let poll_until = |deadline: Instant| loop {
            if pending() {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::yield_now();
        };
        // A short spin before blocking: a robot in lockstep publishes its next state a few
        // hundred microseconds after its plan, and waking a blocked process costs ~100 us on
        // these machines (measured with `cldnav demo --fast`). At 5 Hz the spin costs 0.5 % of
        // a core. A sample found here is served at once, with no system call on its way.
        // Clears the listener, then looks once more: a sample sent before the clearing is seen
        // here, one sent after it leaves a notification that ends the next wait at once. Done
        // only before a wait: while the daemon is served from polling, the listener stays
        // notified and the clients' notifications cost them an atomic operation, no system call.
        let clear_and_look = || -> Result<bool, DaemonError> {
            wake.try_wait(|_| {}).map_err(|e| transport("wake", e))?;
            Ok(pending())
        };
        let mut ready = poll_until(Instant::now() + SPIN_BEFORE_BLOCKING);
        if !ready {
            ready = clear_and_look()?;
        }
        if !ready {
            // A periodic robot: sleep until shortly before its next state is due, then poll
            // through the due time (`arrival.rs`; about 2 ms of polling per period).
            if let Some((from, until)) = forecast.window(Instant::now()) {
                // Sleep until `from`. A wake-up before it is a sample (served at once) or a
                // notification whose sample was already served: then clear and sleep again,
                // so that polling starts only at `from`.
                let mut stop = false;
                while !ready && Instant::now() < from {
                    stop = stop_requested(&waitset, from.saturating_duration_since(Instant::now()))?;
                    if stop {
                        break;
                    }
                    ready = clear_and_look()?;
                }
                if stop {
                    break;
                }
                if !ready {
                    ready = poll_until(until);
                }
                if !ready {
                    ready = clear_and_look()?;
                }
            }
        }
        if !ready && stop_requested(&waitset, Duration::from_millis(500))? {
            break;
        }

        while let Some(request) = server.receive().map_err(|e| transport("control receive", e))? {
            let position = last_state.map_or(Vec2::new(0.0, 0.0), |s| Vec2::new(s.pose[0], s.pose[1]));
            let result = control::apply(request.payload(), &mut mission, position, &obstacles);
            let mut response = ControlResponse {
                accepted: 0,
                reserved: [0; 3],
                message_len: 0,
                config_version,
                message: [0; cldnav_schema::TEXT_LEN],
            };
            match result {
                Ok(message) => {
                    config_version += 1;
                    if request.payload().kind == cldnav_schema::ControlKind::SetReference as u8 {
                        warm.reset();
                    }
                    info!(config_version, %message, "control request applied");
                    response.accepted = 1;
                    response.config_version = config_version;
                    response.message_len = write_text(&mut response.message, &message);
                }
                Err(refusal) => {
                    warn!(%refusal, "control request refused");
                    response.message_len = write_text(&mut response.message, &refusal.to_string());
                }
            }
            if let Err(e) = request.send_copy(response) {
                warn!(error = ?e, "control response could not be sent (client gone?)");
            }
        }

        let mut newest_obstacles = None;
        while let Some(sample) = obstacle_sub.receive().map_err(|e| transport("obstacles receive", e))? {
            newest_obstacles = Some(sample);
        }
        if let Some(sample) = newest_obstacles {
            let checked = validate::obstacles(&sample).and_then(|()| {
                sample
                    .used()
                    .iter()
                    .enumerate()
                    .map(|(i, p)| {
                        let v: Vec<Vec2> = p.used().iter().map(|v| Vec2::new(v[0], v[1])).collect();
                        ConvexPolygon2::new(&v).map_err(|_| InputError::BadPolygon {
                            obstacle: i,
                            issue: validate::PolygonIssue::Degenerate(0),
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()
            });
            match checked {
                Ok(polys) => obstacles = polys,
                Err(e) => {
                    let reason = format!("obstacle sample {} refused: {e}", sample.sequence);
                    refuse!(PlanStatusCode::BadInput, reason, last_state.unwrap_or_default(), now_ns());
                }
            }
        }

        let mut newest_state = None;
        while let Some(sample) = states.receive().map_err(|e| transport("state receive", e))? {
            newest_state = Some(*sample);
        }
        let Some(state) = newest_state else { continue };
        forecast.observe(Instant::now());
        let received_ns = now_ns();
        if let Err(e) = validate::state(&state) {
            refuse!(
                PlanStatusCode::BadInput,
                format!("state sample {} refused: {e}", state.sequence),
                state,
                received_ns
            );
            continue;
        }
        let now = now_ns();
        let limit = settings.stale_after.as_nanos() as u64;
        let refusal = if now.saturating_sub(state.stamp_ns) > limit {
            Some((
                PlanStatusCode::StaleInput,
                format!("state sample {} is {:.3} s old", state.sequence, (now - state.stamp_ns) as f64 * 1e-9),
            ))
        } else if state.stamp_ns.saturating_sub(now) > FUTURE_TOLERANCE.as_nanos() as u64 {
            Some((
                PlanStatusCode::BadInput,
                format!(
                    "state sample {} is stamped {:.3} s in the future",
                    state.sequence,
                    (state.stamp_ns - now) as f64 * 1e-9
                ),
            ))
        } else {
            None
        };
        if let Some((code, reason)) = refusal {
            refuse!(code, reason, state, received_ns);
            continue;
        }
        if let Some(prev) = last_state.filter(|p| p.epoch == state.epoch) {
            let dt = (state.stamp_ns.saturating_sub(prev.stamp_ns) as f64 * 1e-9).min(1.0);
            let (from, to) = (Vec2::new(prev.pose[0], prev.pose[1]), Vec2::new(state.pose[0], state.pose[1]));
            credit_step(&mut ledger, &mission.sensors, &mission.models, &mission.link, from, to, dt);
        }
        last_state = Some(state);
        let robot = RobotState { pose: state.pose, control: state.control, time_s: state.stamp_ns as f64 * 1e-9 };
        let span = debug_span!(
            "solve",
            seq = state.sequence,
            status = tracing::field::Empty,
            solve_ms = tracing::field::Empty,
            mm_iterations = tracing::field::Empty,
            min_clearance_m = tracing::field::Empty
        );
        let _entered = span.enter();
        let snapshot = Snapshot { state: robot, obstacles: &obstacles, mission: &mission, ledger: &ledger };
        let warm_before = warm.state();
        let outcome = planner.plan(&snapshot, &mut warm);
        let min_clearance = outcome.plan.clearance.iter().copied().fold(f64::INFINITY, f64::min);
        span.record("status", outcome.status.name());
        span.record("solve_ms", outcome.diagnostics.solve_ms);
        span.record("mm_iterations", outcome.diagnostics.iterations.len());
        span.record("min_clearance_m", min_clearance);
        let reason = match &outcome.status {
            PlanStatus::BadInput(r) => r.clone(),
            PlanStatus::Unsafe => "plan failed verification; braking plan".to_string(),
            PlanStatus::Infeasible => "no convex program could be solved; braking plan".to_string(),
            _ => String::new(),
        };
        let seq = publish(&outcome, status_code(&outcome.status), &reason, &state, config_version, received_ns)?;
        tracing::debug!(plan = seq, "published");
        observe(&SolveEvent {
            state: Some(robot),
            obstacles: &obstacles,
            mission: &mission,
            config_version,
            ledger: &ledger,
            warm: warm_before,
            outcome: &outcome,
            plan_sequence: seq,
            state_sequence: state.sequence,
        });
    }
    info!(plans = plan_sequence, "cldnav daemon stopping");
    Ok(())
}
