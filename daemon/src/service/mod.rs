//! The daemon: the planner served over iceoryx2 shared memory.
//!
//! Loop over a `Daemon`: wait for input (a short spin, then a WaitSet on the wake event that
//! clients notify after every send; no busy loop; `pacing.rs`), answer control requests
//! (`control.rs`), take the newest obstacles and the newest state (older samples in the
//! buffers are dropped: the daemon never works through a backlog), validate and convert them
//! (`intake.rs`), plan, write the plan in place into a loaned sample (`wire.rs`), publish,
//! notify (`ports.rs`), hand the solve to the observer (the trace writer). Bad input never
//! crashes it: it answers with a `BadInput` plan and serves the next sample.
//!
//! A refused obstacle sample (bad polygons, stale or future stamp) is answered at once for the
//! last state planned from, and then for every state until perception publishes a usable set:
//! the obstacles in force are no longer what perception reports, so no state is planned
//! against them (issue 13: a robot waiting with `next_plan` never saw the refusal, and its next
//! state was planned `Ok` against the old set).

mod control;
mod intake;
pub mod notify;
mod pacing;
mod ports;
mod prefix_lock;
mod robot_binding;
mod wire;

use std::time::Duration;

use cldnav_schema::{now_ns, ControlKind, PlanStatusCode, StateSample};
use tracing::{debug_span, info, warn};

use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::model::learning::{credit_step, DataLedger};
use crate::model::motion::ObstacleMotion;
use crate::planner::mission::Mission;
use crate::planner::{PlanOutcome, PlanStatus, Planner, RobotState, Snapshot, WarmStart, WarmState};
use intake::{ObstacleIntake, Refusal, StateIntake, Taken};
use pacing::{Pacer, Woken};
use ports::Ports;
use wire::PlanHeader;

pub use crate::trace::SolveEvent;
pub use ports::{Instance, OpenError, PublishError, ReceiveError, WaitError};
pub use prefix_lock::LockError;
use prefix_lock::{Attempt, PrefixLock};
use robot_binding::Binding;
pub use wire::CapacityError;

/// The default service prefix.
pub const DEFAULT_PREFIX: &str = cldnav_schema::DEFAULT_PREFIX;

/// Settings of the daemon.
#[derive(Debug, Clone, PartialEq)]
pub struct DaemonSettings {
    /// Service prefix (default "cldnav").
    pub prefix: String,
    /// A state older than this when the daemon takes it is answered with `StaleInput`, and an
    /// obstacle sample older than this is refused with `StaleInput` (default 1 s; perception
    /// publishes at least this often).
    pub stale_after: Duration,
    /// Where every conic program the planner solves is written (Clarabel's JSON), if anywhere
    /// (default none; the binary sets it from `CLDNAV_DUMP_PROGRAMS`).
    pub program_dump: Option<std::path::PathBuf>,
    /// When another daemon already serves the prefix: stop it (SIGTERM, wait up to
    /// [`TAKEOVER_WAIT`], then SIGKILL) and serve in its place, instead of refusing to start
    /// (default false).
    pub takeover: bool,
    /// The supervisor's notification socket (systemd's `$NOTIFY_SOCKET`: a path or `@name`), told
    /// `READY=1` once every port is open and `STOPPING=1` at shutdown (default none).
    pub notify_socket: Option<String>,
}

/// How long a takeover waits for the running daemon to shut down cleanly after SIGTERM before
/// it is killed (a clean shutdown finishes its trace: a solve in progress, then the writer's
/// queue).
pub const TAKEOVER_WAIT: Duration = Duration::from_secs(10);

impl Default for DaemonSettings {
    fn default() -> Self {
        Self {
            prefix: cldnav_schema::DEFAULT_PREFIX.to_string(),
            stale_after: Duration::from_secs(1),
            program_dump: None,
            takeover: false,
            notify_socket: None,
        }
    }
}

/// Why the daemon could not start or stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The mission exceeds a wire capacity.
    #[error("the mission does not fit the wire format: {0}")]
    Capacity(#[from] CapacityError),
    /// An endpoint could not be opened.
    #[error(transparent)]
    Open(#[from] OpenError),
    /// The prefix's lock file could not be used.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// Another daemon serves the prefix (two would both answer every state, from two planners
    /// with separate warm starts, ledgers and configurations).
    #[error(
        "another cldnav daemon already serves prefix \"{prefix}\" ({instance}); stop it, or start this one with --takeover to replace it"
    )]
    AlreadyServing {
        /// The prefix.
        prefix: String,
        /// The running instance.
        instance: Instance,
    },
    /// A takeover could not stop the running daemon.
    #[error(
        "cannot take over prefix \"{prefix}\": the running daemon ({instance}) did not exit after SIGTERM and SIGKILL"
    )]
    Takeover {
        /// The prefix.
        prefix: String,
        /// The running instance.
        instance: Instance,
    },
    /// Waiting for input failed.
    #[error(transparent)]
    Wait(#[from] WaitError),
    /// Taking input from a buffer failed.
    #[error(transparent)]
    Receive(#[from] ReceiveError),
    /// Publishing a plan failed.
    #[error(transparent)]
    Publish(#[from] PublishError),
}

/// The prefix, claimed: this process's daemon node exists under the prefix's name and no
/// earlier daemon serves it (any that did was stopped by a takeover). Claim before creating
/// anything a second instance must not touch (the trace file).
pub struct Claim {
    node: iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>,
    prefix: String,
    /// Held until the daemon ends (the kernel releases it if the process dies).
    _lock: PrefixLock,
}

/// Claims `settings.prefix` for this process: removes what dead nodes left behind, creates the
/// daemon's node (named by the prefix, so that other daemons find it), and refuses with
/// [`DaemonError::AlreadyServing`] when a live daemon came first, or stops it
/// (`settings.takeover`: SIGTERM, then SIGKILL after [`TAKEOVER_WAIT`]).
pub fn claim(settings: &DaemonSettings) -> Result<Claim, DaemonError> {
    let prefix = settings.prefix.as_str();
    let lock = match take_or_name_the_holder(prefix)? {
        Attempt::Taken(lock) => lock,
        Attempt::Held(pid) => {
            let instance = ports::running_instance(prefix, pid);
            if !settings.takeover {
                return Err(DaemonError::AlreadyServing { prefix: prefix.to_string(), instance });
            }
            let mut lock = None;
            stop(prefix, instance, |within| {
                lock = PrefixLock::take_within(prefix, within)?;
                Ok(lock.is_some())
            })?;
            lock.ok_or(DaemonError::Takeover { prefix: prefix.to_string(), instance })?
        }
    };
    let cleaned = ports::clean_dead_nodes();
    if cleaned > 0 {
        info!(cleaned, "removed resources of dead iceoryx2 nodes");
    }
    let node = ports::create_node(prefix)?;
    // A daemon of an earlier release takes no lock: its node is the only sign of it.
    for instance in ports::earlier_instances(&node) {
        if !settings.takeover {
            return Err(DaemonError::AlreadyServing { prefix: prefix.to_string(), instance });
        }
        stop(prefix, instance, |within| Ok(ports::gone_within(&instance, within)))?;
    }
    Ok(Claim { node, prefix: prefix.to_string(), _lock: lock })
}

/// Runs the daemon until SIGINT or SIGTERM: claims the prefix ([`claim`]) and serves it
/// ([`serve`]).
pub fn run(
    mission: Mission,
    initial_obstacles: Vec<ConvexPolygon2>,
    settings: &DaemonSettings,
    observe: impl FnMut(&SolveEvent<'_>),
) -> Result<(), DaemonError> {
    wire::check_capacity(&mission)?;
    let claimed = claim(settings)?;
    serve(claimed, mission, initial_obstacles, settings, observe)
}

/// Serves the claimed prefix until SIGINT or SIGTERM: `mission` from `initial_obstacles` (used
/// until a perception client publishes obstacles), calling `observe` after every published plan.
pub fn serve(
    claimed: Claim,
    mission: Mission,
    initial_obstacles: Vec<ConvexPolygon2>,
    settings: &DaemonSettings,
    observe: impl FnMut(&SolveEvent<'_>),
) -> Result<(), DaemonError> {
    wire::check_capacity(&mission)?;
    // The lock is held (bound, not dropped) until the daemon returns.
    let Claim { node, prefix, _lock } = claimed;
    let prefix = prefix.as_str();
    let ports = Ports::open(node, prefix)?;
    let _guard = ports.attach()?;
    info!(prefix, horizon = mission.settings.horizon, scheme = %mission.scheme, "cldnav daemon serving");
    let notify_socket = settings.notify_socket.as_deref();
    notify::tell(notify_socket, &format!("READY=1\nMAINPID={}\nSTATUS=serving prefix {prefix}", std::process::id()));
    let mut daemon = Daemon::new(&ports, settings, mission, initial_obstacles, observe);
    loop {
        if daemon.pacer.wait(&ports)? == Woken::Stop {
            break;
        }
        daemon.serve_control()?;
        // The state first, then the obstacles: an obstacle sample published before the state
        // is then always in force (or refused) when the state is answered.
        let state = daemon.take_state()?;
        let fresh_refusal = daemon.take_obstacles()?;
        match state {
            StateIntake::Accepted(taken) => match daemon.obstacle_refusal.clone() {
                None => daemon.plan_and_publish(taken)?,
                Some(refusal) => daemon.refuse_for_obstacles(refusal, taken)?,
            },
            StateIntake::Refused(taken, refusal) => daemon.refuse(refusal, taken.sample, Some(taken.received_ns))?,
            StateIntake::Nothing => {
                // No state to answer: the refusal answers the newest state answered so far, so
                // that a robot reading its latest plan sees it at once.
                if let Some(refusal) = daemon.obstacle_refusal.clone().filter(|_| fresh_refusal) {
                    let answered = daemon.last_answered.unwrap_or_default();
                    daemon.refuse(refusal, answered, None)?;
                }
            }
        }
    }
    info!(
        plans = daemon.plan_sequence,
        states_refused = daemon.robot.refused(),
        obstacle_sets_refused = daemon.perception.refused(),
        "cldnav daemon stopping"
    );
    notify::tell(notify_socket, "STOPPING=1");
    Ok(())
}

/// Takes the prefix's lock, or names its holder: a holder that has not written its process id
/// yet (it does right after taking the lock) is given up to 200 ms to.
fn take_or_name_the_holder(prefix: &str) -> Result<Attempt, LockError> {
    for _ in 0..40 {
        match PrefixLock::try_take(prefix)? {
            Attempt::Held(None) => std::thread::sleep(Duration::from_millis(5)),
            attempt => return Ok(attempt),
        }
    }
    PrefixLock::try_take(prefix)
}

/// Stops the daemon `instance` serving `prefix` (`--takeover`): SIGTERM (it shuts down cleanly:
/// trace finished, services removed), up to [`TAKEOVER_WAIT`] for `gone` to see it end, then
/// SIGKILL, two more seconds and the removal of what it left. A clean stop first, because a
/// killed daemon's trace loses its open chunk and its index; and the new daemon opens its ports
/// only after the old one is gone, so that no state is ever answered by both.
fn stop(
    prefix: &str,
    instance: Instance,
    mut gone: impl FnMut(Duration) -> Result<bool, DaemonError>,
) -> Result<(), DaemonError> {
    use iceoryx2_bb_posix::signal::Signal;
    warn!(prefix, %instance, "taking over: stopping the running daemon (SIGTERM)");
    let sent = ports::signal(&instance, Signal::Terminate);
    if gone(if sent { TAKEOVER_WAIT } else { Duration::ZERO })? {
        info!(%instance, "the running daemon has stopped");
        return Ok(());
    }
    warn!(%instance, "the running daemon did not stop; SIGKILL");
    ports::signal(&instance, Signal::Kill);
    if gone(Duration::from_secs(2))? {
        let cleaned = ports::clean_dead_nodes();
        info!(cleaned, "removed resources of the killed daemon");
        Ok(())
    } else {
        Err(DaemonError::Takeover { prefix: prefix.to_string(), instance })
    }
}

/// The daemon's state between plans: its endpoints, the mission and obstacles in force, the
/// planner with its warm start, the data ledger, the last state planned from, the pacing.
struct Daemon<'a, O> {
    ports: &'a Ports,
    stale_after: Duration,
    observe: O,
    /// This instance (its plans carry it).
    epoch: u64,
    plan_sequence: u64,
    config_version: u64,
    mission: Mission,
    obstacles: Vec<ConvexPolygon2>,
    /// The obstacles' motions (empty: all static).
    motions: Vec<ObstacleMotion>,
    /// The obstacle sample's stamp; `None` for the scenario's obstacles, which hold at any time.
    obstacles_stamp_ns: Option<u64>,
    planner: Planner,
    warm: WarmStart,
    ledger: DataLedger,
    last_state: Option<StateSample>,
    /// The newest state answered (planned or refused).
    last_answered: Option<StateSample>,
    /// The refusal of the newest obstacle sample, while no usable one has followed it: every
    /// state is answered with it.
    obstacle_refusal: Option<Refusal>,
    /// Whether the current stall episode (from the first `Stalled` plan until the robot
    /// advances or arrives) has been logged.
    stall_logged: bool,
    /// Whether the current escape episode (consecutive `Escape` plans) has been logged.
    escape_logged: bool,
    pacer: Pacer,
    /// The robot whose states are planned, and the perception whose obstacles are used: the
    /// first publisher of each (`robot_binding.rs`).
    robot: Binding,
    perception: Binding,
}

impl<'a, O: FnMut(&SolveEvent<'_>)> Daemon<'a, O> {
    fn new(
        ports: &'a Ports,
        settings: &DaemonSettings,
        mission: Mission,
        obstacles: Vec<ConvexPolygon2>,
        observe: O,
    ) -> Self {
        let mut planner = Planner::new();
        planner.set_program_dump(settings.program_dump.clone());
        let ledger = mission.empty_ledger();
        Self {
            ports,
            stale_after: settings.stale_after,
            observe,
            epoch: now_ns(),
            plan_sequence: 0,
            config_version: 1,
            mission,
            obstacles,
            motions: Vec::new(),
            obstacles_stamp_ns: None,
            planner,
            warm: WarmStart::default(),
            ledger,
            last_state: None,
            last_answered: None,
            obstacle_refusal: None,
            stall_logged: false,
            escape_logged: false,
            pacer: Pacer::default(),
            robot: Binding::new("state"),
            perception: Binding::new("obstacles"),
        }
    }

    /// Answers every pending control request: applied between solves (a new reference drops
    /// the warm start), each applied one increments the configuration version.
    fn serve_control(&mut self) -> Result<(), DaemonError> {
        while let Some(request) = self.ports.next_request()? {
            let position = self.last_state.map_or(Vec2::new(0.0, 0.0), |s| Vec2::new(s.pose[0], s.pose[1]));
            let response = match control::apply(request.payload(), &mut self.mission, position, &self.obstacles) {
                Ok(message) => {
                    self.config_version += 1;
                    if request.payload().kind == ControlKind::SetReference as u8 {
                        self.warm.reset();
                        self.stall_logged = false;
                    }
                    info!(config_version = self.config_version, %message, "control request applied");
                    wire::control_response(true, self.config_version, &message)
                }
                Err(refusal) => {
                    warn!(%refusal, "control request refused");
                    wire::control_response(false, self.config_version, &refusal.to_string())
                }
            };
            if let Err(e) = request.send_copy(response) {
                warn!(error = ?e, "control response could not be sent (client gone?)");
            }
        }
        Ok(())
    }

    /// Takes the newest obstacle sample: its polygons replace the obstacles in force (and end a
    /// refusal), or its refusal is kept to answer states with; true when a sample was refused
    /// just now.
    fn take_obstacles(&mut self) -> Result<bool, DaemonError> {
        Ok(match intake::take_obstacles(self.ports, &mut self.perception, self.stale_after)? {
            ObstacleIntake::Nothing => false,
            ObstacleIntake::Accepted(set) => {
                if self.obstacle_refusal.take().is_some() {
                    info!("usable obstacles again: planning resumes");
                }
                self.obstacles = set.polygons;
                self.motions = set.motions;
                self.obstacles_stamp_ns = Some(set.stamp_ns);
                false
            }
            ObstacleIntake::Refused(refusal) => {
                self.obstacle_refusal = Some(refusal);
                true
            }
        })
    }

    /// Answers a valid state while the newest obstacle sample stands refused: the refusal, for
    /// this state (the ledger is credited with the step: the robot did move).
    fn refuse_for_obstacles(&mut self, refusal: Refusal, taken: Taken) -> Result<(), DaemonError> {
        self.credit(&taken.sample);
        self.last_state = Some(taken.sample);
        self.refuse(refusal, taken.sample, Some(taken.received_ns))
    }

    /// Takes the newest state: nothing, a state to plan from, or a state to answer with its
    /// refusal.
    fn take_state(&mut self) -> Result<StateIntake, DaemonError> {
        Ok(intake::take_state(self.ports, &mut self.robot, &mut self.pacer, self.stale_after)?)
    }

    /// Credits the ledger with the data collected since the last state, plans from `taken`,
    /// publishes the plan and hands the solve to the observer.
    fn plan_and_publish(&mut self, taken: Taken) -> Result<(), DaemonError> {
        let state = taken.sample;
        self.credit(&state);
        self.last_state = Some(state);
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
        let obstacles_time_s = self.obstacles_time_s(robot.time_s);
        let snapshot = Snapshot::new(robot, &self.obstacles, &self.mission, &self.ledger)
            .with_motions(&self.motions, obstacles_time_s);
        let warm_before = self.warm.state();
        let outcome = self.planner.plan(&snapshot, &mut self.warm);
        let min_clearance = outcome.plan.clearance.iter().copied().fold(f64::INFINITY, f64::min);
        span.record("status", outcome.status.name());
        span.record("solve_ms", outcome.diagnostics.solve_ms);
        span.record("mm_iterations", outcome.diagnostics.iterations.len());
        span.record("min_clearance_m", min_clearance);
        let reason = wire::status_reason(&outcome.status, &outcome.diagnostics.deadline);
        let code = wire::status_code(&outcome.status);
        let seq = self.publish(&outcome, code, &reason, &state, taken.received_ns)?;
        tracing::debug!(plan = seq, "published");
        self.log_stall(&outcome, seq);
        self.log_escape(&outcome, seq);
        if outcome.diagnostics.blocked_passages > warm_before.blocked_passages.len() {
            let closed = outcome.diagnostics.blocked_passages;
            info!(plan = seq, closed, "a passage the robot could not pass is closed to the guide: another route");
        }
        self.observe(Some(robot), warm_before, &outcome, seq, state.sequence);
        Ok(())
    }

    /// Logs a stall once per episode: at its first `Stalled` plan, with the reason; the episode
    /// ends when the robot advances or arrives.
    fn log_stall(&mut self, outcome: &PlanOutcome, plan: u64) {
        use crate::planner::progress::Progress;
        match (&outcome.status, &outcome.diagnostics.progress) {
            (PlanStatus::Stalled(reason), _) if !self.stall_logged => {
                warn!(plan, %reason, "stalled: the robot makes no progress towards its goal");
                self.stall_logged = true;
            }
            (_, Progress::Advancing | Progress::AtGoal) if self.stall_logged => {
                info!(plan, "progress again after a stall");
                self.stall_logged = false;
            }
            _ => {}
        }
    }

    /// Logs an escape once per episode (consecutive `Escape` plans), at its first plan, with the
    /// reason: which mover threatened the braking plan and what the robot does instead.
    fn log_escape(&mut self, outcome: &PlanOutcome, plan: u64) {
        match &outcome.status {
            PlanStatus::Escape(reason) if !self.escape_logged => {
                warn!(plan, %reason, "escape: braking is predicted to be struck by a moving obstacle");
                self.escape_logged = true;
            }
            PlanStatus::Escape(_) => {}
            _ => self.escape_logged = false,
        }
    }

    /// When the obstacles in force were sampled, on the state's clock (the stamp converted as the
    /// state's: ns since the Unix epoch times 1e-9); the scenario's obstacles hold at
    /// `state_time_s`.
    fn obstacles_time_s(&self, state_time_s: f64) -> f64 {
        self.obstacles_stamp_ns.map_or(state_time_s, |ns| ns as f64 * 1e-9)
    }

    /// Credits the ledger with the step from the last state to `state` (same publisher epoch
    /// only; the step's duration capped at 1 s).
    fn credit(&mut self, state: &StateSample) {
        if let Some(prev) = self.last_state.filter(|p| p.epoch == state.epoch) {
            let dt = (state.stamp_ns.saturating_sub(prev.stamp_ns) as f64 * 1e-9).min(1.0);
            let (from, to) = (Vec2::new(prev.pose[0], prev.pose[1]), Vec2::new(state.pose[0], state.pose[1]));
            let m = &self.mission;
            credit_step(&mut self.ledger, &m.sensors, &m.models, &m.link, from, to, dt);
        }
    }

    /// Answers refused input: a plan carrying the refusal's code and reason (no states),
    /// published for `answered` and handed to the observer like any other. `received_ns`
    /// `None`: stamped when the plan is published.
    fn refuse(&mut self, refusal: Refusal, answered: StateSample, received_ns: Option<u64>) -> Result<(), DaemonError> {
        let reason = &refusal.reason;
        warn!(%reason, "refused input");
        let outcome = refusal.outcome();
        let received_ns = received_ns.unwrap_or_else(now_ns);
        let seq = self.publish(&outcome, refusal.code, reason, &answered, received_ns)?;
        let warm = self.warm.state();
        self.observe(None, warm, &outcome, seq, answered.sequence);
        Ok(())
    }

    /// Publishes `outcome` as the next plan, answering `answered`; returns its sequence number.
    fn publish(
        &mut self,
        outcome: &PlanOutcome,
        code: PlanStatusCode,
        reason: &str,
        answered: &StateSample,
        received_ns: u64,
    ) -> Result<u64, DaemonError> {
        self.plan_sequence += 1;
        self.last_answered = Some(*answered);
        let header = PlanHeader {
            received_ns,
            epoch: self.epoch,
            sequence: self.plan_sequence,
            state_epoch: answered.epoch,
            state_sequence: answered.sequence,
            config_version: self.config_version,
        };
        self.ports.publish_plan(|p| wire::fill_plan(p, &header, code, reason, outcome))?;
        Ok(self.plan_sequence)
    }

    /// Hands one published solve to the observer.
    fn observe(
        &mut self,
        state: Option<RobotState>,
        warm: WarmState,
        outcome: &PlanOutcome,
        plan_sequence: u64,
        state_sequence: u64,
    ) {
        let obstacles_time_s = self.obstacles_time_s(state.map_or(0.0, |s| s.time_s));
        (self.observe)(&SolveEvent {
            state,
            obstacles: &self.obstacles,
            motions: &self.motions,
            obstacles_time_s,
            mission: &self.mission,
            config_version: self.config_version,
            ledger: &self.ledger,
            warm,
            outcome,
            plan_sequence,
            state_sequence,
        });
    }
}
