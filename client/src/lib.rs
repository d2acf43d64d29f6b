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
//! client.publish_obstacles(&[vec![[3.0, 4.0], [4.0, 4.0], [4.0, 5.0], [3.0, 5.0]]])?;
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
use cldnav_schema::{now_ns, ControlRequest, ControlResponse, ObstacleSample, PlanSample, StateSample};
use iceoryx2::port::client::Client as RequestClient;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;

pub use cldnav_schema as schema;

/// A plan read in place from shared memory; dereferences to [`PlanSample`].
pub type PlanView = Sample<ipc::Service, PlanSample, ()>;

/// Why [`Client::connect`] failed.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// The iceoryx2 node could not be created.
    #[error("cannot create the iceoryx2 node: {0}")]
    Node(String),
    /// A service could not be opened.
    #[error(transparent)]
    Service(#[from] services::OpenServiceError),
    /// A port could not be created (for example the service's client capacity is exhausted).
    #[error("cannot create a port on {service}: {reason}")]
    Port {
        /// The service.
        service: String,
        /// iceoryx2's error.
        reason: String,
    },
}

/// Why a publish failed.
#[derive(Debug, thiserror::Error)]
pub enum PublishError {
    /// The sample exceeds a capacity; nothing was sent.
    #[error("refused before sending: {0}")]
    Refused(#[from] InputError),
    /// iceoryx2 could not loan or send.
    #[error("cannot send on {service}: {reason}")]
    Transport {
        /// The service.
        service: &'static str,
        /// iceoryx2's error.
        reason: String,
    },
}

/// Why receiving a plan failed.
#[derive(Debug, thiserror::Error)]
#[error("cannot receive a plan: {0}")]
pub struct ReceiveError(String);

/// Why a control request failed.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// No daemon serves the control service under this prefix.
    #[error("no daemon is serving control requests")]
    NoServer,
    /// No response within the timeout.
    #[error("no response within {0:?}")]
    Timeout(Duration),
    /// iceoryx2 failed.
    #[error("control transport failed: {0}")]
    Transport(String),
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

fn port_error(prefix: &str, s: Service, e: impl std::fmt::Debug) -> ConnectError {
    ConnectError::Port { service: s.name(prefix), reason: format!("{e:?}") }
}

impl Client {
    /// Opens the daemon's services under `prefix` (default [`schema::DEFAULT_PREFIX`]). The
    /// daemon need not run yet: samples published before it starts reach it as history.
    pub fn connect(prefix: &str) -> Result<Self, ConnectError> {
        let node = NodeBuilder::new().create::<ipc::Service>().map_err(|e| ConnectError::Node(format!("{e:?}")))?;
        let state = services::state(&node, prefix)?
            .publisher_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::State, e))?;
        let obstacles = services::obstacles(&node, prefix)?
            .publisher_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::Obstacles, e))?;
        let plans = services::plan(&node, prefix)?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::Plan, e))?;
        let control = services::control(&node, prefix)?
            .client_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::Control, e))?;
        let wake = services::event(&node, prefix, Service::Wake)?
            .notifier_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::Wake, e))?;
        let plan_ready = services::event(&node, prefix, Service::PlanReady)?
            .listener_builder()
            .create()
            .map_err(|e| port_error(prefix, Service::PlanReady, e))?;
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
        let loan = self.state.loan_uninit().map_err(|e| transport("state", e))?;
        loan.write_payload(sample).send().map_err(|e| transport("state", e))?;
        self.wake.notify_with_custom_event_id(EventId::new(WAKE_STATE)).map_err(|e| transport("wake", e))?;
        Ok(self.state_sequence)
    }

    /// Publishes the current obstacles (convex polygons as vertex lists), written in place in
    /// shared memory; refuses, without sending, more than the capacities.
    pub fn publish_obstacles(&mut self, polygons: &[Vec<[f64; 2]>]) -> Result<u64, PublishError> {
        self.publish_obstacles_with(|o| o.fill(polygons))
    }

    /// Publishes an obstacle sample written by the caller into a loaned sample (for tests and for
    /// stacks that fill the wire type directly). No validation: the daemon validates.
    pub fn publish_obstacles_raw(&mut self, write: impl FnOnce(&mut ObstacleSample)) -> Result<u64, PublishError> {
        self.publish_obstacles_with(|o| {
            write(o);
            Ok(())
        })
    }

    /// Loans a sample, initialises it in place, lets `write` fill it (a refusal drops the loan
    /// unsent), stamps and sends it, and wakes the daemon.
    fn publish_obstacles_with(
        &mut self,
        write: impl FnOnce(&mut ObstacleSample) -> Result<(), InputError>,
    ) -> Result<u64, PublishError> {
        let mut loan = self.obstacles.loan_uninit().map_err(|e| transport("obstacles", e))?;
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
        p.stamp_ns = now_ns();
        sample.send().map_err(|e| transport("obstacles", e))?;
        self.wake.notify_with_custom_event_id(EventId::new(WAKE_OBSTACLES)).map_err(|e| transport("wake", e))?;
        Ok(self.obstacle_sequence)
    }

    /// The newest plan already received, if any (drains older ones).
    pub fn latest_plan(&mut self) -> Result<Option<PlanView>, ReceiveError> {
        let mut newest = None;
        while let Some(s) = self.plans.receive().map_err(|e| ReceiveError(format!("{e:?}")))? {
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
            self.plan_ready.try_wait(|_| {}).map_err(|e| ReceiveError(format!("{e:?}")))?;
            if let Some(plan) = self.latest_plan()? {
                return Ok(Some(plan));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            self.plan_ready.timed_wait(|_| {}, deadline - now).map_err(|e| ReceiveError(format!("{e:?}")))?;
        }
    }

    /// Like [`Client::next_plan`], but polls shared memory for the first `spin` of `timeout`
    /// (no event system call while it waits; the core is yielded to any other runnable thread
    /// between polls with `sched_yield`), then blocks on the daemon's plan-ready event for the
    /// rest.
    ///
    /// Blocking costs a wake-up once the plan is sent: a few microseconds when this process
    /// slept only briefly, but 100-150 us after sleeping through a solve on the 2-core virtual
    /// machines we measure on (an idle virtual CPU is halted at once and woken by an
    /// inter-processor interrupt through the host). Spinning removes that wake-up at the price
    /// of a busy core while the plan is computed: use it when the robot has a core to spare and
    /// waits for its plan anyway (`cldnav demo --fast --spin` measures both).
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
            let pending = self.control.send_copy(*request).map_err(|e| ControlError::Transport(format!("{e:?}")))?;
            // A request sent while no server is connected is dropped silently: check, retry.
            if pending.number_of_server_connections() == 0 {
                if Instant::now() >= deadline {
                    return Err(ControlError::NoServer);
                }
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
            self.wake
                .notify_with_custom_event_id(EventId::new(WAKE_CONTROL))
                .map_err(|e| ControlError::Transport(format!("{e:?}")))?;
            loop {
                if let Some(r) = pending.receive().map_err(|e| ControlError::Transport(format!("{e:?}")))? {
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

fn transport(service: &'static str, e: impl std::fmt::Debug) -> PublishError {
    PublishError::Transport { service, reason: format!("{e:?}") }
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
