//! The thin client a robot stack links to talk to the cldnav daemon over iceoryx2 shared
//! memory: publish state and obstacles (loaned and written in place), wait for the next plan or
//! take the latest (read in place, no copy), and send control requests.
//!
//! ```no_run
//! use std::time::Duration;
//! use cldnav_client::Client;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut client = Client::connect("cldnav")?;
//! client.publish_obstacles(&[vec![[3.0, 4.0], [4.0, 4.0], [4.0, 5.0], [3.0, 5.0]]], &[])?;
//! let seq = client.publish_state([1.0, 5.0, 0.0], [0.0, 0.0])?;
//! if let Some(plan) = client.next_plan(Duration::from_millis(500))? {
//!     assert_eq!(plan.state_sequence, seq);
//!     println!("first control: {:?}", plan.controls()[0]);
//! }
//! # Ok(())
//! # }
//! ```
#![deny(missing_docs)]

use std::time::{Duration, Instant};

use cldnav_schema::services::{self, Service, WAKE_CONTROL, WAKE_OBSTACLES, WAKE_STATE};
use cldnav_schema::validate::InputError;
pub use cldnav_schema::MotionWire;
use cldnav_schema::{now_ns, ControlRequest, ControlResponse, ObstacleSample, PlanSample, StateSample};
use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::client::{Client as RequestClient, RequestSendError};
use iceoryx2::port::listener::{Listener, ListenerCreateError, ListenerWaitError};
use iceoryx2::port::notifier::{Notifier, NotifierCreateError, NotifierNotifyError};
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::port::{LoanError, SendError};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::client::ClientCreateError;

pub use cldnav_schema as schema;

/// A plan read in place from shared memory; dereferences to [`PlanSample`].
pub type PlanView = Sample<ipc::Service, PlanSample, ()>;

/// Why [`Client::connect`] failed.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// The iceoryx2 node could not be created.
    #[error("cannot create the iceoryx2 node")]
    Node(#[source] NodeCreationFailure),
    /// A service could not be opened.
    #[error(transparent)]
    Service(#[from] services::OpenServiceError),
    /// Another live process already publishes states on this prefix: one robot per prefix (the
    /// daemon plans only the first robot's states; a second one's would be dropped).
    #[error("another robot is connected to prefix \"{prefix}\" (a live process publishes its states there); one robot per prefix: stop it, or use another prefix")]
    RobotConnected {
        /// The prefix.
        prefix: String,
    },
    /// A port could not be created (for example the service's client capacity is exhausted).
    #[error("cannot create a port on {service}")]
    Port {
        /// The service.
        service: String,
        /// iceoryx2's error.
        #[source]
        source: PortError,
    },
}

/// iceoryx2's refusal to create a port.
#[derive(Debug, thiserror::Error)]
pub enum PortError {
    /// A publisher.
    #[error("publisher")]
    Publisher(#[source] PublisherCreateError),
    /// A subscriber.
    #[error("subscriber")]
    Subscriber(#[source] SubscriberCreateError),
    /// A request-response client.
    #[error("request-response client")]
    Client(#[source] ClientCreateError),
    /// An event notifier.
    #[error("notifier")]
    Notifier(#[source] NotifierCreateError),
    /// An event listener.
    #[error("listener")]
    Listener(#[source] ListenerCreateError),
}

/// Why a publish failed.
#[derive(Debug, thiserror::Error)]
pub enum PublishError {
    /// The sample exceeds a capacity; nothing was sent.
    #[error("refused before sending: {0}")]
    Refused(#[from] InputError),
    /// iceoryx2 could not loan, send or notify.
    #[error("cannot send on {service}")]
    Transport {
        /// The service.
        service: &'static str,
        /// iceoryx2's error.
        #[source]
        source: SendFailure,
    },
}

/// What iceoryx2 refused while a sample was sent.
#[derive(Debug, thiserror::Error)]
pub enum SendFailure {
    /// No sample could be loaned.
    #[error("loan")]
    Loan(#[source] LoanError),
    /// The sample could not be sent.
    #[error("send")]
    Send(#[source] SendError),
    /// The wake event could not be notified.
    #[error("wake notification")]
    Notify(#[source] NotifierNotifyError),
}

/// Why receiving a plan failed.
#[derive(Debug, thiserror::Error)]
pub enum ReceiveError {
    /// The plan subscriber failed.
    #[error("cannot receive a plan")]
    Receive(#[source] iceoryx2::port::ReceiveError),
    /// Waiting on the plan-ready event failed.
    #[error("cannot wait for a plan")]
    Wait(#[source] ListenerWaitError),
    /// SIGINT or SIGTERM arrived while waiting (a process that let iceoryx2 handle termination
    /// requests, e.g. by calling `Node::wait`): not a failure, the robot loop should stop.
    #[error("interrupted by a termination request")]
    Interrupted,
}

/// Why a control request failed.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// No daemon serves the control service under this prefix.
    #[error("no daemon is serving control requests")]
    NoServer,
    /// No response within the timeout.
    #[error("no response within {0:?}")]
    Timeout(Duration),
    /// The request could not be sent.
    #[error("cannot send the control request")]
    Send(#[source] RequestSendError),
    /// The wake event could not be notified.
    #[error("cannot wake the daemon")]
    Notify(#[source] NotifierNotifyError),
    /// The response could not be received.
    #[error("cannot receive the control response")]
    Receive(#[source] iceoryx2::port::ReceiveError),
}

/// A connection to one daemon, identified by its service prefix.
pub struct Client {
    node: Node<ipc::Service>,
    state: Publisher<ipc::Service, StateSample, ()>,
    obstacles: Publisher<ipc::Service, ObstacleSample, ()>,
    plans: Subscriber<ipc::Service, PlanSample, ()>,
    control: RequestClient<ipc::Service, ControlRequest, (), ControlResponse, ()>,
    wake: Notifier<ipc::Service>,
    plan_ready: Listener<ipc::Service>,
    epoch: u64,
    state_sequence: u64,
    obstacle_sequence: u64,
}

/// Removes the resources of dead iceoryx2 processes (a robot killed with SIGKILL leaves its
/// ports registered until somebody does).
fn remove_dead_nodes() {
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::<ipc::Service>::Dead(view) = state {
            let _ = view.try_remove_stale_resources();
        }
        CallbackProgression::Continue
    });
}

fn port_error(prefix: &str, s: Service, source: PortError) -> ConnectError {
    ConnectError::Port { service: s.name(prefix), source }
}

impl Client {
    /// Opens the daemon's services under `prefix` (default [`schema::DEFAULT_PREFIX`]). The
    /// daemon need not run yet: samples published before it starts reach it as history.
    ///
    /// One robot per prefix: when another live process already publishes states there, this
    /// fails with [`ConnectError::RobotConnected`] (resources of dead processes, a robot killed
    /// earlier, are cleaned first). The daemon enforces the same on its side: it plans only the
    /// first state publisher's states while that one is connected.
    ///
    /// One round trip (it needs a running daemon, `cldnav daemon --scenario factory`):
    ///
    /// ```no_run
    /// use std::time::Duration;
    ///
    /// use cldnav_client::schema::{PlanStatusCode, DEFAULT_PREFIX};
    /// use cldnav_client::{Client, MotionWire};
    ///
    /// fn main() -> Result<(), Box<dyn std::error::Error>> {
    ///     let mut client = Client::connect(DEFAULT_PREFIX)?;
    ///     // What perception sees (convex polygons, world frame): a crate, and a cart moving
    ///     // at 0.5 m/s along y.
    ///     let crate_box = vec![[3.4, 4.7], [4.6, 4.7], [4.6, 5.7], [3.4, 5.7]];
    ///     let cart = vec![[6.5, 2.0], [7.5, 2.0], [7.5, 2.6], [6.5, 2.6]];
    ///     client.publish_obstacles(&[crate_box, cart], &[MotionWire::STATIC, MotionWire::velocity(0.0, 0.5)])?;
    ///     // The state measured now: pose (x, y, theta) and the control being applied (v, omega).
    ///     let sequence = client.publish_state([1.0, 5.0, 0.0], [0.0, 0.0])?;
    ///
    ///     let plan = client.next_plan(Duration::from_millis(500))?.ok_or("no plan within 500 ms")?;
    ///     if plan.state_sequence != sequence {
    ///         return Err(format!("the plan answers state {}, not {sequence}", plan.state_sequence).into());
    ///     }
    ///     match plan.status_code() {
    ///         Some(PlanStatusCode::Ok | PlanStatusCode::Degraded) => {
    ///             let [v, omega] = plan.controls()[0];
    ///             println!("apply v = {v:.2} m/s, omega = {omega:.2} rad/s for one step");
    ///         }
    ///         other => println!("no plan to follow ({other:?}): {}; stop the robot", plan.reason()),
    ///     }
    ///     Ok(())
    /// }
    /// ```
    pub fn connect(prefix: &str) -> Result<Self, ConnectError> {
        let node = NodeBuilder::new().create::<ipc::Service>().map_err(ConnectError::Node)?;
        let state_service = services::state(&node, prefix)?;
        let state = state_service
            .publisher_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::State, PortError::Publisher(e)))?;
        if state_service.dynamic_config().number_of_publishers() > 1 {
            remove_dead_nodes();
            if state_service.dynamic_config().number_of_publishers() > 1 {
                return Err(ConnectError::RobotConnected { prefix: prefix.to_string() });
            }
        }
        let obstacles = services::obstacles(&node, prefix)?
            .publisher_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::Obstacles, PortError::Publisher(e)))?;
        let plans = services::plan(&node, prefix)?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::Plan, PortError::Subscriber(e)))?;
        let control = services::control(&node, prefix)?
            .client_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::Control, PortError::Client(e)))?;
        let wake = services::event(&node, prefix, Service::Wake)?
            .notifier_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::Wake, PortError::Notifier(e)))?;
        let plan_ready = services::event(&node, prefix, Service::PlanReady)?
            .listener_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::PlanReady, PortError::Listener(e)))?;
        Ok(Self {
            node,
            state,
            obstacles,
            plans,
            control,
            wake,
            plan_ready,
            epoch: now_ns(),
            state_sequence: 0,
            obstacle_sequence: 0,
        })
    }

    /// This client's epoch (its samples carry it).
    pub fn epoch(&self) -> u64 {
        self.epoch
    }

    /// The iceoryx2 node (for example to wait on it or to watch for termination requests).
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// Publishes a state stamped now; returns its sequence number.
    pub fn publish_state(&mut self, pose: [f64; 3], control: [f64; 2]) -> Result<u64, PublishError> {
        self.publish_state_at(pose, control, now_ns())
    }

    /// Publishes a state with an explicit stamp (ns since the Unix epoch).
    pub fn publish_state_at(&mut self, pose: [f64; 3], control: [f64; 2], stamp_ns: u64) -> Result<u64, PublishError> {
        self.state_sequence += 1;
        let sample = StateSample { epoch: self.epoch, sequence: self.state_sequence, stamp_ns, pose, control };
        let loan = self.state.loan_uninit().map_err(|e| transport("state", SendFailure::Loan(e)))?;
        loan.write_payload(sample).send().map_err(|e| transport("state", SendFailure::Send(e)))?;
        self.wake
            .notify_with_custom_event_id(EventId::new(WAKE_STATE))
            .map_err(|e| transport("wake", SendFailure::Notify(e)))?;
        Ok(self.state_sequence)
    }

    /// Publishes a state sample written by the caller, every field included (epoch, sequence
    /// and stamp are not touched: for tests and for stacks that fill the wire type directly).
    /// No validation: the daemon validates.
    pub fn publish_state_raw(&mut self, sample: StateSample) -> Result<(), PublishError> {
        let loan = self.state.loan_uninit().map_err(|e| transport("state", SendFailure::Loan(e)))?;
        loan.write_payload(sample).send().map_err(|e| transport("state", SendFailure::Send(e)))?;
        self.wake
            .notify_with_custom_event_id(EventId::new(WAKE_STATE))
            .map_err(|e| transport("wake", SendFailure::Notify(e)))?;
        Ok(())
    }

    /// Publishes the current obstacles (convex polygons as vertex lists) and how each moves
    /// (`motions`: empty for all static, otherwise one per polygon, valid at the sample's
    /// stamp, now), written in place in shared memory; refuses, without sending, more than the
    /// capacities, a motion list of another length, and a motion out of range (the error names
    /// the field, `obstacles[i].motion.vx`).
    pub fn publish_obstacles(
        &mut self,
        polygons: &[Vec<[f64; 2]>],
        motions: &[MotionWire],
    ) -> Result<u64, PublishError> {
        self.publish_obstacles_at(polygons, motions, now_ns())
    }

    /// Like [`Client::publish_obstacles`], with an explicit perception stamp (ns since the Unix
    /// epoch), at which the motions hold. The daemon refuses a set older than its stale limit
    /// (1 s by default) like a state: publish obstacles at least that often.
    pub fn publish_obstacles_at(
        &mut self,
        polygons: &[Vec<[f64; 2]>],
        motions: &[MotionWire],
        stamp_ns: u64,
    ) -> Result<u64, PublishError> {
        for (i, m) in motions.iter().enumerate() {
            cldnav_schema::validate::motion(i, m)?;
        }
        self.publish_obstacles_with(|o| o.fill_moving(polygons, motions), stamp_ns)
    }

    /// Publishes an obstacle sample written by the caller into a loaned, zeroed sample, every
    /// field included (epoch, sequence and stamp as written: for tests that send arbitrary
    /// bytes). No validation: the daemon validates.
    pub fn publish_obstacles_bytes(&mut self, write: impl FnOnce(&mut ObstacleSample)) -> Result<(), PublishError> {
        let mut loan = self.obstacles.loan_uninit().map_err(|e| transport("obstacles", SendFailure::Loan(e)))?;
        // SAFETY: placement_default initialises every field of the loaned sample in place.
        let mut sample = unsafe {
            ObstacleSample::placement_default(loan.payload_mut().as_mut_ptr());
            loan.assume_init()
        };
        write(sample.payload_mut());
        sample.send().map_err(|e| transport("obstacles", SendFailure::Send(e)))?;
        self.wake
            .notify_with_custom_event_id(EventId::new(WAKE_OBSTACLES))
            .map_err(|e| transport("wake", SendFailure::Notify(e)))?;
        Ok(())
    }

    /// Publishes an obstacle sample written by the caller into a loaned sample (for tests and for
    /// stacks that fill the wire type directly). No validation: the daemon validates.
    pub fn publish_obstacles_raw(&mut self, write: impl FnOnce(&mut ObstacleSample)) -> Result<u64, PublishError> {
        self.publish_obstacles_with(
            |o| {
                write(o);
                Ok(())
            },
            now_ns(),
        )
    }

    /// Loans a sample, initialises it in place, lets `write` fill it (a refusal drops the loan
    /// unsent), stamps it with `stamp_ns`, sends it, and wakes the daemon.
    fn publish_obstacles_with(
        &mut self,
        write: impl FnOnce(&mut ObstacleSample) -> Result<(), InputError>,
        stamp_ns: u64,
    ) -> Result<u64, PublishError> {
        let mut loan = self.obstacles.loan_uninit().map_err(|e| transport("obstacles", SendFailure::Loan(e)))?;
        // SAFETY: placement_default initialises every field of the loaned, uninitialised sample
        // in place; only then is it assumed initialised.
        let mut sample = unsafe {
            ObstacleSample::placement_default(loan.payload_mut().as_mut_ptr());
            loan.assume_init()
        };
        write(sample.payload_mut())?;
        self.obstacle_sequence += 1;
        let p = sample.payload_mut();
        p.epoch = self.epoch;
        p.sequence = self.obstacle_sequence;
        p.stamp_ns = stamp_ns;
        sample.send().map_err(|e| transport("obstacles", SendFailure::Send(e)))?;
        self.wake
            .notify_with_custom_event_id(EventId::new(WAKE_OBSTACLES))
            .map_err(|e| transport("wake", SendFailure::Notify(e)))?;
        Ok(self.obstacle_sequence)
    }

    /// The descriptor that becomes readable when the daemon signals a plan, for a robot stack
    /// that waits on its own poll loop (epoll, mio, ...) for several sources at once. When it
    /// fires, take the plan with [`Client::next_plan`] with a zero timeout, which also clears
    /// it. Valid while the client lives.
    pub fn plan_ready_fd(&self) -> std::os::fd::BorrowedFd<'_> {
        // SAFETY: the listener owns the descriptor and keeps it open, unchanged, for its
        // lifetime, which the borrow of `self` bounds.
        unsafe { std::os::fd::BorrowedFd::borrow_raw(self.plan_ready.file_descriptor().native_handle()) }
    }

    /// The newest plan already received, if any (drains older ones).
    pub fn latest_plan(&mut self) -> Result<Option<PlanView>, ReceiveError> {
        let mut newest = None;
        while let Some(s) = self.plans.receive().map_err(ReceiveError::Receive)? {
            newest = Some(s);
        }
        Ok(newest)
    }

    /// Waits up to `timeout` for a plan that has not been returned before, and returns the newest.
    pub fn next_plan(&mut self, timeout: Duration) -> Result<Option<PlanView>, ReceiveError> {
        let deadline = Instant::now() + timeout;
        loop {
            // Clear the listener before receiving, so that a notification for a plan that
            // arrives meanwhile is not lost.
            self.plan_ready.try_wait(|_| {}).map_err(ReceiveError::Wait)?;
            if let Some(plan) = self.latest_plan()? {
                return Ok(Some(plan));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            match self.plan_ready.timed_wait(|_| {}, deadline - now) {
                Ok(_) => {}
                // A signal ended the wait: SIGINT or SIGTERM (iceoryx2's handler recorded it)
                // ends it for good; any other signal only restarts it.
                Err(ListenerWaitError::InterruptSignal) => {
                    if self.node.wait(Duration::ZERO).is_err() {
                        return Err(ReceiveError::Interrupted);
                    }
                }
                Err(e) => return Err(ReceiveError::Wait(e)),
            }
        }
    }

    /// Like [`Client::next_plan`], but polls shared memory for the first `spin` of `timeout`
    /// (no event system call while it waits; the core is yielded to any other runnable thread
    /// between polls with `sched_yield`), then blocks on the daemon's plan-ready event for the
    /// rest.
    ///
    /// Blocking costs a wake-up once the plan is sent, small when this process slept only
    /// briefly, large after sleeping through a solve on a virtual machine that halts an idle
    /// CPU at once and wakes it by an inter-processor interrupt through the host (figures:
    /// docs/latency.md). Spinning removes that wake-up at the price of a busy core while the
    /// plan is computed: use it when the robot has a core to spare and waits for its plan
    /// anyway (`cldnav demo --fast --spin` measures both).
    pub fn next_plan_spin(&mut self, timeout: Duration, spin: Duration) -> Result<Option<PlanView>, ReceiveError> {
        let started = Instant::now();
        let spin_until = started + spin.min(timeout);
        while Instant::now() < spin_until {
            if let Some(plan) = self.latest_plan()? {
                return Ok(Some(plan));
            }
            std::thread::yield_now();
        }
        self.next_plan(timeout.saturating_sub(started.elapsed()))
    }

    /// Sends a control request and waits up to `timeout` for the daemon's answer.
    pub fn control(&mut self, request: &ControlRequest, timeout: Duration) -> Result<ControlResponse, ControlError> {
        let deadline = Instant::now() + timeout;
        loop {
            let pending = self.control.send_copy(*request).map_err(ControlError::Send)?;
            // A request sent while no server is connected is dropped silently: check, retry.
            if pending.number_of_server_connections() == 0 {
                if Instant::now() >= deadline {
                    return Err(ControlError::NoServer);
                }
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
            self.wake.notify_with_custom_event_id(EventId::new(WAKE_CONTROL)).map_err(ControlError::Notify)?;
            loop {
                if let Some(r) = pending.receive().map_err(ControlError::Receive)? {
                    return Ok(*r);
                }
                if Instant::now() >= deadline {
                    return Err(ControlError::Timeout(timeout));
                }
                std::thread::sleep(Duration::from_micros(200));
            }
        }
    }
}

fn transport(service: &'static str, source: SendFailure) -> PublishError {
    PublishError::Transport { service, source }
}

/// A blank control request of `kind` (every other field zero); fill the fields it uses.
pub fn control_request(kind: schema::ControlKind) -> ControlRequest {
    let mut r = std::mem::MaybeUninit::<ControlRequest>::uninit();
    // SAFETY: placement_default initialises every field.
    let mut r = unsafe {
        ControlRequest::placement_default(r.as_mut_ptr());
        r.assume_init()
    };
    r.kind = kind as u8;
    r
}

/// A request that switches the daemon to `scheme` (`SetScheme`, every other field zero).
pub fn set_scheme_request(scheme: schema::SchemeCode) -> ControlRequest {
    let mut r = control_request(schema::ControlKind::SetScheme);
    r.scheme = scheme as u8;
    r
}

/// A request that sets the daemon's replan deadline (`SetDeadline`): `Some(d)` for `d` (0.1 ms
/// to 60 s, refused otherwise; rounded down to whole microseconds), `None` for the default (half
/// the step T0).
pub fn set_deadline_request(deadline: Option<Duration>) -> ControlRequest {
    let mut r = control_request(schema::ControlKind::SetDeadline);
    r.deadline_us = deadline.map_or(0, |d| u32::try_from(d.as_micros()).unwrap_or(u32::MAX));
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    extern "C" {
        fn pthread_kill(thread: std::os::unix::thread::RawPthread, signal: std::ffi::c_int) -> std::ffi::c_int;
    }
    const SIGINT: std::ffi::c_int = 2;
    const SIGWINCH: std::ffi::c_int = 28;

    #[test]
    fn a_termination_request_while_waiting_for_a_plan_is_interrupted_not_an_error() {
        use std::os::unix::thread::JoinHandleExt;
        let prefix = format!("cldnav-client-test-{}-interrupt", std::process::id());
        let (ready_tx, ready) = std::sync::mpsc::channel();
        let waiter = std::thread::spawn(move || {
            let mut client = Client::connect(&prefix).expect("connect");
            // As a robot loop does: let iceoryx2 handle SIGINT and SIGTERM.
            assert!(client.node().wait(Duration::ZERO).is_ok());
            let started = Instant::now();
            ready_tx.send(()).expect("the test thread listens");
            let result = client.next_plan(Duration::from_secs(20));
            (result.map(|p| p.is_some()), started.elapsed())
        });
        // Timed from the moment the thread starts waiting (connecting takes long on a loaded
        // machine): another signal first (it must only restart the wait), then SIGINT, both to
        // the waiting thread.
        ready.recv_timeout(Duration::from_secs(30)).expect("the thread connects and starts waiting");
        std::thread::sleep(Duration::from_millis(300));
        let thread = waiter.as_pthread_t();
        // SAFETY: the thread is alive (it waits up to 20 s) and both signals have handlers or
        // are ignored by default (SIGWINCH).
        assert_eq!(unsafe { pthread_kill(thread, SIGWINCH) }, 0);
        std::thread::sleep(Duration::from_millis(200));
        // SAFETY: as above; iceoryx2's handler for SIGINT was installed by `Node::wait`.
        assert_eq!(unsafe { pthread_kill(thread, SIGINT) }, 0);
        let (result, waited) = waiter.join().expect("the waiting thread");
        assert!(matches!(result, Err(ReceiveError::Interrupted)), "{result:?}");
        assert!(waited >= Duration::from_millis(500) && waited < Duration::from_secs(10), "{waited:?}");
    }
}
