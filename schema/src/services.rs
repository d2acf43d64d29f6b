//! Service names under a prefix, and the one place where each service's settings live: every
//! process opens the services through these functions, so their settings always agree.

use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::builder::request_response::RequestResponseOpenOrCreateError;
use iceoryx2::service::port_factory::{event, publish_subscribe, request_response};
use iceoryx2::service::service_name::ServiceNameError;

use crate::{ControlRequest, ControlResponse, ObstacleSample, PlanSample, StateSample};

/// The default prefix of the service names.
pub const DEFAULT_PREFIX: &str = "cldnav";

/// Most robot-stack clients of one daemon.
pub const MAX_CLIENTS: usize = 16;

/// The services of the daemon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Service {
    /// Robot state, robot to daemon (publish-subscribe).
    State,
    /// Obstacle polygons, perception to daemon (publish-subscribe).
    Obstacles,
    /// Plans, daemon to robot (publish-subscribe).
    Plan,
    /// Control requests and responses (request-response).
    Control,
    /// Wakes the daemon: clients notify after sending state, obstacles or a request (event).
    Wake,
    /// Wakes clients: the daemon notifies after publishing a plan (event).
    PlanReady,
}

impl Service {
    /// The service's name under `prefix`: `<prefix>/<service>`.
    pub fn name(self, prefix: &str) -> String {
        let leaf = match self {
            Service::State => "state",
            Service::Obstacles => "obstacles",
            Service::Plan => "plan",
            Service::Control => "control",
            Service::Wake => "wake",
            Service::PlanReady => "plan-ready",
        };
        format!("{prefix}/{leaf}")
    }
}

/// Event id a client sends on [`Service::Wake`] after publishing state.
pub const WAKE_STATE: usize = 1;
/// Event id after publishing obstacles.
pub const WAKE_OBSTACLES: usize = 2;
/// Event id after sending a control request.
pub const WAKE_CONTROL: usize = 3;

/// Why a service could not be opened.
#[derive(Debug, thiserror::Error)]
#[error("cannot open service {service}")]
pub struct OpenServiceError {
    /// The service name.
    pub service: String,
    /// What iceoryx2 refused.
    #[source]
    pub cause: OpenServiceCause,
}

/// What iceoryx2 refused when a service was opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenServiceCause {
    /// The name is not a valid service name.
    #[error("invalid service name")]
    Name(#[source] ServiceNameError),
    /// The publish-subscribe service could not be opened or created.
    #[error("publish-subscribe service")]
    PublishSubscribe(#[source] PublishSubscribeOpenOrCreateError),
    /// The request-response service could not be opened or created.
    #[error("request-response service")]
    RequestResponse(#[source] RequestResponseOpenOrCreateError),
    /// The event service could not be opened or created.
    #[error("event service")]
    Event(#[source] EventOpenOrCreateError),
}

fn service_name(prefix: &str, s: Service) -> Result<ServiceName, OpenServiceError> {
    let name = s.name(prefix);
    ServiceName::new(&name).map_err(|e| OpenServiceError { service: name.clone(), cause: OpenServiceCause::Name(e) })
}

fn open_error(prefix: &str, s: Service, cause: OpenServiceCause) -> OpenServiceError {
    OpenServiceError { service: s.name(prefix), cause }
}

/// The state service: the newest samples win (safe overflow), a late subscriber gets the last one.
pub fn state<S: iceoryx2::service::Service>(
    node: &Node<S>,
    prefix: &str,
) -> Result<publish_subscribe::PortFactory<S, StateSample, ()>, OpenServiceError> {
    node.service_builder(&service_name(prefix, Service::State)?)
        .publish_subscribe::<StateSample>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(8)
        .history_size(1)
        .max_publishers(MAX_CLIENTS)
        .max_subscribers(MAX_CLIENTS)
        .open_or_create()
        .map_err(|e| open_error(prefix, Service::State, OpenServiceCause::PublishSubscribe(e)))
}

/// The obstacle service: newest wins, a late subscriber gets the last set.
pub fn obstacles<S: iceoryx2::service::Service>(
    node: &Node<S>,
    prefix: &str,
) -> Result<publish_subscribe::PortFactory<S, ObstacleSample, ()>, OpenServiceError> {
    node.service_builder(&service_name(prefix, Service::Obstacles)?)
        .publish_subscribe::<ObstacleSample>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(4)
        .history_size(1)
        .max_publishers(MAX_CLIENTS)
        .max_subscribers(MAX_CLIENTS)
        .open_or_create()
        .map_err(|e| open_error(prefix, Service::Obstacles, OpenServiceCause::PublishSubscribe(e)))
}

/// The plan service: newest wins, a late subscriber gets the last plan.
pub fn plan<S: iceoryx2::service::Service>(
    node: &Node<S>,
    prefix: &str,
) -> Result<publish_subscribe::PortFactory<S, PlanSample, ()>, OpenServiceError> {
    node.service_builder(&service_name(prefix, Service::Plan)?)
        .publish_subscribe::<PlanSample>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(4)
        .history_size(1)
        .max_publishers(2)
        .max_subscribers(MAX_CLIENTS)
        .open_or_create()
        .map_err(|e| open_error(prefix, Service::Plan, OpenServiceCause::PublishSubscribe(e)))
}

/// The control service.
pub fn control<S: iceoryx2::service::Service>(
    node: &Node<S>,
    prefix: &str,
) -> Result<request_response::PortFactory<S, ControlRequest, (), ControlResponse, ()>, OpenServiceError> {
    node.service_builder(&service_name(prefix, Service::Control)?)
        .request_response::<ControlRequest, ControlResponse>()
        .max_clients(MAX_CLIENTS)
        .max_servers(2)
        .max_active_requests_per_client(4)
        .max_response_buffer_size(2)
        .open_or_create()
        .map_err(|e| open_error(prefix, Service::Control, OpenServiceCause::RequestResponse(e)))
}

/// An event service ([`Service::Wake`] or [`Service::PlanReady`]).
pub fn event<S: iceoryx2::service::Service>(
    node: &Node<S>,
    prefix: &str,
    which: Service,
) -> Result<event::PortFactory<S>, OpenServiceError> {
    node.service_builder(&service_name(prefix, which)?)
        .event()
        .max_notifiers(MAX_CLIENTS + 2)
        .max_listeners(MAX_CLIENTS + 2)
        .open_or_create()
        .map_err(|e| open_error(prefix, which, OpenServiceCause::Event(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn service_names_live_under_the_prefix() {
        assert_eq!(Service::Plan.name(DEFAULT_PREFIX), "cldnav/plan");
        assert_eq!(Service::State.name("robot7"), "robot7/state");
    }
}
