//! The node's topics: what it subscribes and publishes, with QoS chosen to match what ROS users
//! publish. Inputs are read best effort where a sensor may publish best effort (a best-effort
//! reader matches both kinds of writer) and reliably for goals and routes (RViz and planners
//! publish them reliably, and a lost goal is not repeated); outputs are reliable, newest first.

use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{MessageTypeName, Name, Node, Publisher, QosProfile, Subscription};
use thiserror::Error;

use crate::msg::costmap_converter::ObstacleArrayMsg;
use crate::msg::diagnostic_msgs::DiagnosticArray;
use crate::msg::geometry_msgs::{PoseStamped, Twist, TwistStamped};
use crate::msg::nav_msgs::{Odometry, Path};
use crate::msg::sensor_msgs::LaserScan;
use crate::msg::visualization_msgs::MarkerArray;
use crate::settings::Topics;

/// A topic could not be created.
#[derive(Debug, Error)]
pub enum PortError {
    /// The name is no valid ROS name.
    #[error("`{name}` is no valid ROS topic name: {why}")]
    Name {
        /// The name.
        name: String,
        /// Why.
        why: String,
    },
    /// DDS refused the topic, reader or writer.
    #[error("cannot create the DDS entities of `{name}`")]
    Create {
        /// The name.
        name: String,
        /// Why.
        #[source]
        source: ros2_client::CreateError,
    },
}

/// cmd_vel, plain or stamped (a start-time setting).
pub enum CmdVel {
    /// `geometry_msgs/Twist`.
    Plain(Publisher<Twist>),
    /// `geometry_msgs/TwistStamped`.
    Stamped(Publisher<TwistStamped>),
}

/// Every topic of the node.
pub struct Ports {
    /// Odometry in.
    pub odom: Subscription<Odometry>,
    /// Scans in.
    pub scan: Subscription<LaserScan>,
    /// Goals in.
    pub goal: Subscription<PoseStamped>,
    /// Routes in.
    pub path: Subscription<Path>,
    /// Tracked obstacles in.
    pub obstacles: Subscription<ObstacleArrayMsg>,
    /// cmd_vel out.
    pub cmd_vel: CmdVel,
    /// The local plan out.
    pub local_plan: Publisher<Path>,
    /// Markers out.
    pub markers: Publisher<MarkerArray>,
    /// Diagnostics out.
    pub diagnostics: Publisher<DiagnosticArray>,
}

/// A topic name split into the namespace and base name ros2-client takes (`/a/b` is `/a`, `b`;
/// a relative name is taken from the root).
pub fn name(topic: &str) -> Result<Name, PortError> {
    let full = if topic.starts_with('/') { topic.to_string() } else { format!("/{topic}") };
    let (ns, base) = full.rsplit_once('/').unwrap_or(("", full.as_str()));
    let ns = if ns.is_empty() { "/" } else { ns };
    Name::new(ns, base).map_err(|e| PortError::Name { name: topic.into(), why: e.to_string() })
}

fn sensor_qos() -> QosProfile {
    QosProfile::subscription_default().history(History::KeepLast { depth: 5 })
}

fn command_qos() -> QosProfile {
    QosProfile::publisher_default().durability(Durability::Volatile).history(History::KeepLast { depth: 10 })
}

/// Outputs: reliable (so that reliable readers, diagnostic aggregators among them, match), but a
/// full send window drops the message rather than block the loop that sends cmd_vel.
fn output_qos() -> QosProfile {
    command_qos().reliability_reliable(WhenFull::Fail)
}

fn subscribe<M: 'static>(
    node: &mut Node,
    topic: &str,
    kind: (&str, &str),
    qos: QosProfile,
) -> Result<Subscription<M>, PortError> {
    let create = |source| PortError::Create { name: topic.into(), source };
    let t = node.create_topic(&name(topic)?, MessageTypeName::new(kind.0, kind.1), &qos).map_err(create)?;
    node.create_subscription(&t, Some(qos)).map_err(create)
}

fn advertise<M: serde::Serialize>(node: &mut Node, topic: &str, kind: (&str, &str)) -> Result<Publisher<M>, PortError> {
    let create = |source| PortError::Create { name: topic.into(), source };
    let qos = output_qos();
    let t = node.create_topic(&name(topic)?, MessageTypeName::new(kind.0, kind.1), &qos).map_err(create)?;
    node.create_publisher(&t, Some(qos)).map_err(create)
}

impl Ports {
    /// Creates every topic of `topics` on `node`.
    pub fn new(node: &mut Node, topics: &Topics, stamped: bool) -> Result<Self, PortError> {
        let cmd_vel = if stamped {
            CmdVel::Stamped(advertise(node, &topics.cmd_vel, ("geometry_msgs", "TwistStamped"))?)
        } else {
            CmdVel::Plain(advertise(node, &topics.cmd_vel, ("geometry_msgs", "Twist"))?)
        };
        Ok(Self {
            odom: subscribe(node, &topics.odom, ("nav_msgs", "Odometry"), sensor_qos())?,
            scan: subscribe(node, &topics.scan, ("sensor_msgs", "LaserScan"), sensor_qos())?,
            goal: subscribe(node, &topics.goal, ("geometry_msgs", "PoseStamped"), command_qos())?,
            path: subscribe(node, &topics.path, ("nav_msgs", "Path"), command_qos())?,
            obstacles: subscribe(
                node,
                &topics.obstacles,
                ("costmap_converter_msgs", "ObstacleArrayMsg"),
                sensor_qos(),
            )?,
            cmd_vel,
            local_plan: advertise(node, &topics.local_plan, ("nav_msgs", "Path"))?,
            markers: advertise(node, &topics.markers, ("visualization_msgs", "MarkerArray"))?,
            diagnostics: advertise(node, &topics.diagnostics, ("diagnostic_msgs", "DiagnosticArray"))?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_names_split_into_namespace_and_base() {
        assert_eq!(name("/odom").unwrap().to_string(), "/odom");
        assert_eq!(name("/cldnav/markers").unwrap().to_string(), "/cldnav/markers");
        assert_eq!(name("scan").unwrap().to_string(), "/scan");
        assert!(name("/bad name").is_err());
    }
}
