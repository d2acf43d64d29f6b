//! Every service's settings, read back from iceoryx2 as the functions of `services.rs` set them.

use iceoryx2::prelude::*;

use crate::services::{self, Service};

/// The messaging pattern of a service.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pattern {
    /// Publish-subscribe.
    PublishSubscribe,
    /// Request-response.
    RequestResponse,
    /// Event.
    Event,
}

impl Pattern {
    /// Lowercase name with underscores.
    pub fn name(self) -> &'static str {
        match self {
            Pattern::PublishSubscribe => "publish_subscribe",
            Pattern::RequestResponse => "request_response",
            Pattern::Event => "event",
        }
    }
}

/// One service: its name under the prefix, pattern, payload types and settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ServiceLayout {
    /// The name after `<prefix>/` (`plan-ready`).
    pub leaf: String,
    /// The messaging pattern.
    pub pattern: Pattern,
    /// Payload type names (Rust): one for publish-subscribe, request then response for
    /// request-response, none for events.
    pub payloads: Vec<&'static str>,
    /// Every setting a builder can set, as iceoryx2 recorded it in the service's static
    /// configuration, sorted by name (booleans as 0 or 1).
    pub settings: Vec<(&'static str, usize)>,
}

/// Why the service settings could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LayoutError {
    /// The process-local iceoryx2 node could not be created.
    #[error("cannot create a process-local iceoryx2 node")]
    Node(#[source] iceoryx2::node::NodeCreationFailure),
    /// A service could not be opened through `services.rs`.
    #[error(transparent)]
    Service(#[from] services::OpenServiceError),
}

fn leaf(s: Service) -> String {
    s.name("").trim_start_matches('/').to_string()
}

/// Every service, with its settings read back from iceoryx2: each is opened through the
/// functions of `services.rs` (the ones every process uses) on a process-local node under a
/// throwaway prefix, so what is reported is what those functions set, not a copy of it.
pub fn service_layouts() -> Result<Vec<ServiceLayout>, LayoutError> {
    let node = NodeBuilder::new().create::<local::Service>().map_err(LayoutError::Node)?;
    let prefix = format!("cldnav-layout-{}-{}", std::process::id(), crate::now_ns());
    let mut out = Vec::new();
    let pub_sub = |c: &iceoryx2::service::static_config::publish_subscribe::StaticConfig| {
        vec![
            ("history_size", c.history_size()),
            ("max_nodes", c.max_nodes()),
            ("max_publishers", c.max_publishers()),
            ("max_subscribers", c.max_subscribers()),
            ("safe_overflow", usize::from(c.has_safe_overflow())),
            ("subscriber_max_borrowed_samples", c.subscriber_max_borrowed_samples()),
            ("subscriber_max_buffer_size", c.subscriber_max_buffer_size()),
        ]
    };
    let state = services::state(&node, &prefix)?;
    out.push(ServiceLayout {
        leaf: leaf(Service::State),
        pattern: Pattern::PublishSubscribe,
        payloads: vec!["StateSample"],
        settings: pub_sub(state.static_config()),
    });
    let obstacles = services::obstacles(&node, &prefix)?;
    out.push(ServiceLayout {
        leaf: leaf(Service::Obstacles),
        pattern: Pattern::PublishSubscribe,
        payloads: vec!["ObstacleSample"],
        settings: pub_sub(obstacles.static_config()),
    });
    let plan = services::plan(&node, &prefix)?;
    out.push(ServiceLayout {
        leaf: leaf(Service::Plan),
        pattern: Pattern::PublishSubscribe,
        payloads: vec!["PlanSample"],
        settings: pub_sub(plan.static_config()),
    });
    let control = services::control(&node, &prefix)?;
    let c = control.static_config();
    out.push(ServiceLayout {
        leaf: leaf(Service::Control),
        pattern: Pattern::RequestResponse,
        payloads: vec!["ControlRequest", "ControlResponse"],
        settings: vec![
            ("fire_and_forget_requests", usize::from(c.does_support_fire_and_forget_requests())),
            ("max_active_requests_per_client", c.max_active_requests_per_client()),
            ("max_borrowed_responses_per_pending_response", c.max_borrowed_responses_per_pending_response()),
            ("max_clients", c.max_clients()),
            ("max_loaned_requests", c.max_loaned_requests()),
            ("max_nodes", c.max_nodes()),
            ("max_response_buffer_size", c.max_response_buffer_size()),
            ("max_servers", c.max_servers()),
            ("safe_overflow_for_requests", usize::from(c.has_safe_overflow_for_requests())),
            ("safe_overflow_for_responses", usize::from(c.has_safe_overflow_for_responses())),
        ],
    });
    for which in [Service::Wake, Service::PlanReady] {
        let event = services::event(&node, &prefix, which)?;
        let c = event.static_config();
        out.push(ServiceLayout {
            leaf: leaf(which),
            pattern: Pattern::Event,
            payloads: Vec::new(),
            settings: vec![
                ("event_id_max_value", c.event_id_max_value()),
                ("max_listeners", c.max_listeners()),
                ("max_nodes", c.max_nodes()),
                ("max_notifiers", c.max_notifiers()),
            ],
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_service_is_listed_with_its_settings() {
        let services = service_layouts().unwrap();
        assert_eq!(services.len(), 6);
        let state = &services[0];
        assert_eq!(state.leaf, "state");
        assert!(state.settings.contains(&("history_size", 1)));
    }
}
