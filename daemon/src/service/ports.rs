//! The daemon's iceoryx2 endpoints: the node, the state and obstacle subscribers, the plan
//! publisher, the control server, the wake listener, the plan-ready notifier and the WaitSet,
//! opened once through the schema's service functions; the removal of what dead nodes left
//! behind; the daemon's node, named by its prefix, and the other daemons serving that prefix;
//! and one typed error per kind of operation, with iceoryx2's error as the source.

use std::time::{Duration, Instant};

use cldnav_schema::services::{self, Service};
use cldnav_schema::{now_ns, ControlRequest, ControlResponse, ObstacleSample, PlanSample, StateSample};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::node::{NodeCreationFailure, NodeView};
use iceoryx2::port::listener::{Listener, ListenerCreateError, ListenerWaitError};
use iceoryx2::port::notifier::{Notifier, NotifierCreateError, NotifierNotifyError};
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::server::Server;
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::port::{LoanError, SendError};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use iceoryx2::service::port_factory::server::ServerCreateError;
use iceoryx2::waitset::{WaitSetAttachmentError, WaitSetCreateError, WaitSetGuard, WaitSetRunError, WaitSetRunResult};
use iceoryx2_bb_posix::process::{Process, ProcessId};
use iceoryx2_bb_posix::signal::Signal;

use super::robot_binding::{Binding, PublisherId};

/// Why the daemon's endpoints could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The iceoryx2 node could not be created.
    #[error("cannot create the iceoryx2 node")]
    Node(#[source] NodeCreationFailure),
    /// The prefix does not give a valid node name.
    #[error("cannot name the daemon's node \"{0}\"")]
    NodeName(String),
    /// A service could not be opened.
    #[error(transparent)]
    Service(#[from] services::OpenServiceError),
    /// The state or obstacle subscriber could not be created.
    #[error("cannot create the {service:?} subscriber")]
    Subscriber {
        /// Which service.
        service: Service,
        /// iceoryx2's error.
        #[source]
        source: SubscriberCreateError,
    },
    /// The plan publisher could not be created.
    #[error("cannot create the plan publisher")]
    Publisher(#[source] PublisherCreateError),
    /// The control server could not be created.
    #[error("cannot create the control server")]
    Server(#[source] ServerCreateError),
    /// The wake listener could not be created.
    #[error("cannot create the wake listener")]
    Listener(#[source] ListenerCreateError),
    /// The plan-ready notifier could not be created.
    #[error("cannot create the plan-ready notifier")]
    Notifier(#[source] NotifierCreateError),
    /// The WaitSet could not be created.
    #[error("cannot create the waitset")]
    WaitSet(#[source] WaitSetCreateError),
    /// The wake listener could not be attached to the WaitSet.
    #[error("cannot attach the wake listener to the waitset")]
    Attach(#[source] WaitSetAttachmentError),
}

/// Why waiting for input failed.
#[derive(Debug, thiserror::Error)]
pub enum WaitError {
    /// The wake listener could not be cleared.
    #[error("cannot clear the wake listener")]
    Wake(#[source] ListenerWaitError),
    /// The WaitSet failed while waiting.
    #[error("the waitset failed")]
    WaitSet(#[source] WaitSetRunError),
}

/// Why a sample or a request could not be taken from its buffer.
#[derive(Debug, thiserror::Error)]
pub enum ReceiveError {
    /// From the state subscriber.
    #[error("cannot receive a state sample")]
    State(#[source] iceoryx2::port::ReceiveError),
    /// From the obstacle subscriber.
    #[error("cannot receive an obstacle sample")]
    Obstacles(#[source] iceoryx2::port::ReceiveError),
    /// From the control server.
    #[error("cannot receive a control request")]
    Control(#[source] iceoryx2::port::ReceiveError),
}

/// Why a plan could not be published.
#[derive(Debug, thiserror::Error)]
pub enum PublishError {
    /// No plan sample could be loaned.
    #[error("cannot loan a plan sample")]
    Loan(#[source] LoanError),
    /// The plan sample could not be sent.
    #[error("cannot send the plan sample")]
    Send(#[source] SendError),
    /// The plan-ready event could not be notified.
    #[error("cannot notify plan-ready")]
    Notify(#[source] NotifierNotifyError),
}

/// A control request taken from the server, answered with [`ActiveRequest::send_copy`].
pub(crate) type Request = ActiveRequest<ipc::Service, ControlRequest, (), ControlResponse, ()>;

/// The daemon's endpoints. Fields are declared in the reverse order of their creation, so that
/// they are dropped as locals created in that order would be.
pub(crate) struct Ports {
    waitset: WaitSet<ipc::Service>,
    plan_ready: Notifier<ipc::Service>,
    wake: Listener<ipc::Service>,
    control: Server<ipc::Service, ControlRequest, (), ControlResponse, ()>,
    plans: Publisher<ipc::Service, PlanSample, ()>,
    obstacles: Subscriber<ipc::Service, ObstacleSample, ()>,
    obstacle_service: PortFactory<ipc::Service, ObstacleSample, ()>,
    states: Subscriber<ipc::Service, StateSample, ()>,
    state_service: PortFactory<ipc::Service, StateSample, ()>,
    _node: Node<ipc::Service>,
}

/// Another daemon serving the same prefix: the prefix lock's holder, with its node when it has
/// one (found through the node's name).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Instance {
    /// Its process id, when iceoryx2 recorded it (always on Linux).
    pub pid: Option<i32>,
    /// Its iceoryx2 node id (as `iox2 node list` shows it).
    pub node: u128,
}

impl std::fmt::Display for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.pid, self.node) {
            (Some(pid), 0) => write!(f, "process {pid}"),
            (Some(pid), node) => write!(f, "process {pid}, iceoryx2 node {node:x}"),
            (None, 0) => write!(f, "process unknown"),
            (None, node) => write!(f, "process unknown, iceoryx2 node {node:x}"),
        }
    }
}

/// The name of the daemon's iceoryx2 node under `prefix`: `cldnav daemon <prefix>` (a prefix
/// too long for a node name is replaced by its FNV-1a hash). Other daemons find it by this name.
pub(crate) fn node_name(prefix: &str) -> String {
    let name = format!("cldnav daemon {prefix}");
    if name.len() <= NodeName::max_len() {
        return name;
    }
    let hash = prefix.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
    format!("cldnav daemon #{hash:016x}")
}

/// Creates the daemon's node, named by `prefix` ([`node_name`]).
pub(crate) fn create_node(prefix: &str) -> Result<Node<ipc::Service>, OpenError> {
    let name = node_name(prefix);
    let node_name = NodeName::new(&name).map_err(|_| OpenError::NodeName(name.clone()))?;
    NodeBuilder::new().name(&node_name).create::<ipc::Service>().map_err(OpenError::Node)
}

/// The other live daemons of `node`'s prefix that came first: nodes of the same name created
/// earlier (ties broken by node id). Every daemon runs this check after creating its own node,
/// so of two started at once exactly the later one sees the other.
pub(crate) fn earlier_instances(node: &Node<ipc::Service>) -> Vec<Instance> {
    let own = *node.id();
    let rank = |id: &iceoryx2::identifiers::UniqueNodeId| {
        (id.creation_time::<ipc::Service>().ok().map(|t| t.as_duration()), *id)
    };
    let own_rank = rank(&own);
    let mut found = Vec::new();
    let _ = Node::<ipc::Service>::list(node.config(), |state| {
        if let NodeState::<ipc::Service>::Alive(view) = state {
            let same_name = view.details().as_ref().is_some_and(|d| d.name() == node.name());
            if same_name && *view.id() != own && rank(view.id()) < own_rank {
                let pid = view.details().as_ref().map(|d| d.process_id().value());
                found.push(Instance { pid, node: view.id().value() });
            }
        }
        CallbackProgression::Continue
    });
    found
}

/// The daemon serving `prefix` as its node shows it (the first alive node of the prefix's name),
/// or else the process `pid` (the prefix lock's holder, which may not have created its node yet).
pub(crate) fn running_instance(prefix: &str, pid: Option<i32>) -> Instance {
    let name = NodeName::new(&node_name(prefix)).ok();
    let mut found = None;
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::<ipc::Service>::Alive(view) = &state {
            if found.is_none() && view.details().as_ref().is_some_and(|d| Some(d.name()) == name.as_ref()) {
                let node_pid = view.details().as_ref().map(|d| d.process_id().value());
                found = Some(Instance { pid: pid.or(node_pid), node: view.id().value() });
            }
        }
        CallbackProgression::Continue
    });
    found.unwrap_or(Instance { pid, node: 0 })
}

/// Whether the node of `instance` is gone within `within` (polled every 20 ms).
pub(crate) fn gone_within(instance: &Instance, within: Duration) -> bool {
    let deadline = std::time::Instant::now() + within;
    while alive(instance) {
        if std::time::Instant::now() >= deadline {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    true
}

/// Whether the node of `instance` is still alive.
fn alive(instance: &Instance) -> bool {
    let mut alive = false;
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::<ipc::Service>::Alive(view) = &state {
            alive |= view.id().value() == instance.node;
        }
        CallbackProgression::Continue
    });
    alive
}

/// Sends `signal` to the process of `instance`; false when it has no known process or the
/// signal could not be sent.
pub(crate) fn signal(instance: &Instance, signal: Signal) -> bool {
    instance.pid.is_some_and(|pid| Process::from_pid(ProcessId::new(pid)).send_signal(signal).is_ok())
}

/// Removes the shared-memory resources of dead iceoryx2 nodes (for example a daemon killed with
/// SIGKILL); returns how many nodes were cleaned.
pub(crate) fn clean_dead_nodes() -> usize {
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

/// Whether iceoryx2 lists the publisher `id` on `service` (a closed port is not listed; a dead process's is, until its resources are removed).
fn listed<T: std::fmt::Debug + ZeroCopySend + 'static>(
    service: &PortFactory<ipc::Service, T, ()>,
    id: PublisherId,
) -> bool {
    use iceoryx2::service::port_factory::PortFactory as _;
    let mut found = false;
    service.dynamic_config().list_publishers(|d| {
        found = d.publisher_id.value() == id;
        if found {
            CallbackProgression::Stop
        } else {
            CallbackProgression::Continue
        }
    });
    found
}

/// The newest sample in `subscriber`'s buffer that `binding` admits from its publisher; the
/// others are dropped.
fn newest_admitted<T: std::fmt::Debug + ZeroCopySend + 'static>(
    subscriber: &Subscriber<ipc::Service, T, ()>,
    service: &PortFactory<ipc::Service, T, ()>,
    binding: &mut Binding,
    gone_after: Duration,
) -> Result<Option<Sample<ipc::Service, T, ()>>, iceoryx2::port::ReceiveError> {
    let mut newest = None;
    while let Some(sample) = subscriber.receive()? {
        let from = sample.header().publisher_id().value();
        if binding.admit(from, Instant::now(), gone_after, |id| listed(service, id)) {
            newest = Some(sample);
        }
    }
    Ok(newest)
}

impl Ports {
    /// Opens every endpoint of the daemon under `prefix` on `node`.
    pub(crate) fn open(node: Node<ipc::Service>, prefix: &str) -> Result<Self, OpenError> {
        let state_service = services::state(&node, prefix)?;
        let states = state_service
            .subscriber_builder()
            .create()
            .map_err(|source| OpenError::Subscriber { service: Service::State, source })?;
        let obstacle_service = services::obstacles(&node, prefix)?;
        let obstacles = obstacle_service
            .subscriber_builder()
            .create()
            .map_err(|source| OpenError::Subscriber { service: Service::Obstacles, source })?;
        let plans = services::plan(&node, prefix)?.publisher_builder().create().map_err(OpenError::Publisher)?;
        let control = services::control(&node, prefix)?.server_builder().create().map_err(OpenError::Server)?;
        let wake =
            services::event(&node, prefix, Service::Wake)?.listener_builder().create().map_err(OpenError::Listener)?;
        let plan_ready = services::event(&node, prefix, Service::PlanReady)?
            .notifier_builder()
            .create()
            .map_err(OpenError::Notifier)?;
        let waitset = WaitSetBuilder::new().create::<ipc::Service>().map_err(OpenError::WaitSet)?;
        Ok(Self {
            waitset,
            plan_ready,
            wake,
            control,
            plans,
            obstacles,
            obstacle_service,
            states,
            state_service,
            _node: node,
        })
    }

    /// Attaches the wake listener to the WaitSet; the attachment lasts as long as the guard.
    pub(crate) fn attach(&self) -> Result<WaitSetGuard<'_, '_, ipc::Service>, OpenError> {
        self.waitset.attach_notification(&self.wake).map_err(OpenError::Attach)
    }

    /// Whether a state, an obstacle sample or a control request waits in its buffer (shared
    /// memory reads only, no system call; a port error counts as nothing pending).
    pub(crate) fn pending(&self) -> bool {
        self.states.has_samples().unwrap_or(false)
            || self.obstacles.has_samples().unwrap_or(false)
            || self.control.has_requests().unwrap_or(false)
    }

    /// Consumes the wake listener's pending notifications without blocking.
    pub(crate) fn clear_wake(&self) -> Result<(), WaitError> {
        self.wake.try_wait(|_| {}).map_err(WaitError::Wake)?;
        Ok(())
    }

    /// Waits on the wake event up to `timeout`; true on SIGINT or SIGTERM.
    pub(crate) fn stop_requested(&self, timeout: Duration) -> Result<bool, WaitError> {
        match self.waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout) {
            Ok(WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt) => Ok(true),
            Ok(_) => Ok(false),
            Err(e) => Err(WaitError::WaitSet(e)),
        }
    }

    /// The next pending control request, if any.
    pub(crate) fn next_request(&self) -> Result<Option<Request>, ReceiveError> {
        self.control.receive().map_err(ReceiveError::Control)
    }

    /// The newest obstacle sample of the bound perception ([`Binding`]), read in place; older
    /// ones in the buffer, and every other publisher's, are dropped.
    pub(crate) fn newest_obstacles(
        &self,
        binding: &mut Binding,
        gone_after: Duration,
    ) -> Result<Option<Sample<ipc::Service, ObstacleSample, ()>>, ReceiveError> {
        newest_admitted(&self.obstacles, &self.obstacle_service, binding, gone_after).map_err(ReceiveError::Obstacles)
    }

    /// The newest state sample of the bound robot ([`Binding`]); older ones in the buffer, and
    /// every other publisher's, are dropped.
    pub(crate) fn newest_state(
        &self,
        binding: &mut Binding,
        gone_after: Duration,
    ) -> Result<Option<StateSample>, ReceiveError> {
        let newest = newest_admitted(&self.states, &self.state_service, binding, gone_after);
        Ok(newest.map_err(ReceiveError::State)?.map(|sample| *sample))
    }

    /// Loans a plan sample, initialises it in place, lets `fill` write it, stamps it with the
    /// publication time, sends it and notifies plan-ready.
    pub(crate) fn publish_plan(&self, fill: impl FnOnce(&mut PlanSample)) -> Result<(), PublishError> {
        let mut loan = self.plans.loan_uninit().map_err(PublishError::Loan)?;
        // SAFETY: placement_default initialises every field of the loaned sample in place.
        let mut sample = unsafe {
            PlanSample::placement_default(loan.payload_mut().as_mut_ptr());
            loan.assume_init()
        };
        fill(sample.payload_mut());
        sample.payload_mut().stamp_ns = now_ns();
        sample.send().map_err(PublishError::Send)?;
        self.plan_ready.notify().map_err(PublishError::Notify)?;
        Ok(())
    }
}
