//! Starting the bridge: settings checked, the map read, the daemon connected, the ROS node
//! created with its parameters, topics and FollowPath action, its spinner (the parameter
//! services) and the action on threads of their own.

use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use cldnav_client::{Client, ConnectError};
use ros2_client::action::{ActionServerQosPolicies, AsyncActionServer};
use ros2_client::qos::{Durability, History};
use ros2_client::{ActionTypeName, Context, ContextOptions, NodeName, NodeOptions, QosProfile, ServiceMapping};
use thiserror::Error;
use tracing::info;

use crate::bridge::{Bridge, Parts};
use crate::follow_path;
use crate::map_file::{self, MapFileError};
use crate::msg::nav2_msgs::{FollowPathFeedback, FollowPathGoal, FollowPathResult};
use crate::ros_ports::{self, PortError, Ports};
use crate::settings::{Settings, SettingsError};

/// How long the bridge waits for the daemon to come up.
const CONNECT_FOR: Duration = Duration::from_secs(30);

/// Why the bridge did not start.
#[derive(Debug, Error)]
pub enum StartError {
    /// A setting is out of range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// The map file cannot be used.
    #[error(transparent)]
    MapFile(#[from] MapFileError),
    /// Perception cannot use the map.
    #[error("perception cannot use the map")]
    Map(#[source] cldnav_perception::MapError),
    /// Perception's settings are out of range.
    #[error("perception's settings")]
    Perception(#[source] cldnav_perception::SettingsError),
    /// No daemon answered on the prefix.
    #[error(
        "no cldnav daemon on prefix \"{prefix}\" within {CONNECT_FOR:?} (start it: cldnav daemon --prefix {prefix})"
    )]
    Connect {
        /// The prefix.
        prefix: String,
        /// The last failure.
        #[source]
        source: ConnectError,
    },
    /// DDS could not be started.
    #[error("cannot start DDS (domain {domain})")]
    Dds {
        /// The domain.
        domain: u16,
        /// Why.
        #[source]
        source: ros2_client::CreateError,
    },
    /// The ROS node could not be created.
    #[error("cannot create the ROS node `{name}`: {why}")]
    Node {
        /// Its name.
        name: String,
        /// Why.
        why: String,
    },
    /// A topic could not be created.
    #[error(transparent)]
    Port(#[from] PortError),
    /// The action server could not be created.
    #[error("cannot create the FollowPath action `{name}`")]
    Action {
        /// Its name.
        name: String,
        /// Why.
        #[source]
        source: ros2_client::CreateError,
    },
    /// The loop's wait on its sources (epoll) could not be set up.
    #[error("cannot set up the loop's wait on DDS and the daemon's plan event")]
    Wait(#[source] std::io::Error),
    /// A thread could not be started.
    #[error("cannot start the {what} thread")]
    Thread {
        /// Which.
        what: &'static str,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// Connects to the daemon on `prefix`, retrying while it is not there yet.
fn connect(prefix: &str) -> Result<Client, StartError> {
    let until = Instant::now() + CONNECT_FOR;
    let mut said = false;
    loop {
        match Client::connect(prefix) {
            Ok(c) => return Ok(c),
            Err(e @ ConnectError::RobotConnected { .. }) => {
                return Err(StartError::Connect { prefix: prefix.into(), source: e })
            }
            Err(e) if Instant::now() >= until => return Err(StartError::Connect { prefix: prefix.into(), source: e }),
            Err(_) => {
                if !said {
                    info!(prefix, "waiting for the daemon");
                    said = true;
                }
                std::thread::sleep(Duration::from_millis(200));
            }
        }
    }
}

fn spawn(what: &'static str, f: impl FnOnce() + Send + 'static) -> Result<(), StartError> {
    std::thread::Builder::new()
        .name(format!("cldnav-{what}"))
        .spawn(f)
        .map(|_| ())
        .map_err(|source| StartError::Thread { what, source })
}

fn action_qos() -> ActionServerQosPolicies {
    let service =
        QosProfile::publisher_default().durability(Durability::Volatile).history(History::KeepLast { depth: 10 });
    let status =
        QosProfile::publisher_default().durability(Durability::TransientLocal).history(History::KeepLast { depth: 1 });
    ActionServerQosPolicies {
        goal_service: service.clone(),
        result_service: service.clone(),
        cancel_service: service.clone(),
        feedback_publisher: service,
        status_publisher: status,
    }
}

/// Starts everything of `settings`; the bridge's loop is then [`Bridge::run`].
pub fn start(settings: Settings) -> Result<Bridge, StartError> {
    settings.validate()?;
    let map = match settings.map_file.as_str() {
        "" => Vec::new(),
        path => map_file::load(Path::new(path), &settings.frame_id)?.polygons,
    };
    let client = connect(&settings.prefix)?;
    let domain = settings.domain_id;
    let context = Context::with_options(ContextOptions::new().domain_id(domain))
        .map_err(|source| StartError::Dds { domain, source })?;
    let (params_tx, params_rx) = mpsc::channel();
    let initial = settings.clone();
    let mut options = NodeOptions::new()
        .enable_rosout(true)
        .start_parameter_services(true)
        .parameter_validator(Box::new(move |name, value| {
            initial.with(name, value).map(|_| ()).map_err(|e| e.to_string())
        }))
        .parameter_set_action(Box::new(move |name, value| {
            let _ = params_tx.send((name.to_string(), value.clone()));
            Ok(())
        }));
    for (name, value) in settings.parameters() {
        options = options.declare_parameter(name, value);
    }
    let node_error = |why: String| StartError::Node { name: settings.node_name.clone(), why };
    let node_name = NodeName::new("/", &settings.node_name).map_err(|e| node_error(e.to_string()))?;
    let mut node = context.new_node(node_name, options).map_err(|e| node_error(e.to_string()))?;
    let ports = Ports::new(&mut node, &settings.topics, settings.cmd_vel_stamped)?;
    let action_name = &settings.topics.follow_path;
    let server = node
        .create_action_server::<FollowPathGoal, FollowPathResult, FollowPathFeedback>(
            ServiceMapping::Enhanced,
            &ros_ports::name(action_name)?,
            &ActionTypeName::new("nav2_msgs", "FollowPath"),
            action_qos(),
        )
        .map_err(|source| StartError::Action { name: action_name.clone(), source })?;
    let (follow, end) = follow_path::link();
    spawn("action", move || futures::executor::block_on(follow_path::serve(AsyncActionServer::new(server), end)))?;
    let spinner = node.spinner().map_err(|e| node_error(e.to_string()))?;
    spawn("spinner", move || {
        let _ = futures::executor::block_on(spinner.spin());
    })?;
    info!(node = %node.fully_qualified_name(), prefix = %settings.prefix, domain, "bridge started");
    Bridge::new(Parts { settings, node, ports, client, map, params: params_rx, follow })
}
