//! The bridge's settings: defaults a ROS user expects, `validate()` beside them, and the same
//! names as ROS parameters (readable and settable through the parameter services) and as
//! command-line flags (`frame_id` is `--frame-id`).
//!
//! Parameters that shape the node (the prefix, topic names, message types, the map and its
//! frame) take effect at start only: setting one to another value is refused with that reason. The rest take
//! effect at once.

use ros2_client::ParameterValue;
use thiserror::Error;

/// Topic and action names.
#[derive(Debug, Clone, PartialEq)]
pub struct Topics {
    /// `nav_msgs/Odometry` in.
    pub odom: String,
    /// `sensor_msgs/LaserScan` in.
    pub scan: String,
    /// `geometry_msgs/PoseStamped` goal in.
    pub goal: String,
    /// `nav_msgs/Path` route in.
    pub path: String,
    /// `costmap_converter_msgs/ObstacleArrayMsg` in.
    pub obstacles: String,
    /// `geometry_msgs/Twist` (or `TwistStamped`) out.
    pub cmd_vel: String,
    /// `nav_msgs/Path` out: the plan's states.
    pub local_plan: String,
    /// `visualization_msgs/MarkerArray` out.
    pub markers: String,
    /// `diagnostic_msgs/DiagnosticArray` out.
    pub diagnostics: String,
    /// The `nav2_msgs/action/FollowPath` action served.
    pub follow_path: String,
}

impl Default for Topics {
    fn default() -> Self {
        Self {
            odom: "/odom".into(),
            scan: "/scan".into(),
            goal: "/goal_pose".into(),
            path: "/plan".into(),
            obstacles: "/cldnav/obstacles".into(),
            cmd_vel: "/cmd_vel".into(),
            local_plan: "/local_plan".into(),
            markers: "/cldnav/markers".into(),
            diagnostics: "/diagnostics".into(),
            follow_path: "/follow_path".into(),
        }
    }
}

/// Everything the bridge is told.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The daemon's iceoryx2 service prefix.
    pub prefix: String,
    /// The ROS node's name.
    pub node_name: String,
    /// The DDS domain (default: `ROS_DOMAIN_ID`, else 0).
    pub domain_id: u16,
    /// The one fixed frame of poses, paths and obstacles.
    pub frame_id: String,
    /// The robot's body frame (odometry's `child_frame_id`).
    pub base_frame: String,
    /// The laser's frame (the scan's `frame_id`).
    pub laser_frame: String,
    /// The laser's pose on the robot `(x, y, yaw)`, body frame (there is no tf).
    pub laser_pose: [f64; 3],
    /// Topic and action names.
    pub topics: Topics,
    /// Publish `TwistStamped` instead of `Twist` on the cmd_vel topic.
    pub cmd_vel_stamped: bool,
    /// How often cmd_vel is sent, Hz.
    pub cmd_rate_hz: f64,
    /// How often a state is sent to the daemon for a replan, Hz.
    pub replan_rate_hz: f64,
    /// The daemon's plan step T0, seconds: the control `k` of a plan holds from `k T0` after the
    /// state it answers (the daemon's scenario's `step_s`).
    pub plan_step_s: f64,
    /// Without a new plan for this long, cmd_vel is zero, seconds.
    pub plan_timeout_s: f64,
    /// Without odometry for this long, no state is sent and cmd_vel is zero, seconds.
    pub odom_timeout_s: f64,
    /// A `Stalled` plan is followed for this long (the planner may be turning the robot round to
    /// another route), then cmd_vel is zero until it is not stalled, seconds.
    pub stalled_grace_s: f64,
    /// Known static obstacles, a JSON file (`map_file.rs`); empty: none.
    pub map_file: String,
    /// The laser's range noise (one sigma), metres.
    pub range_sigma: f64,
    /// The robot's outline in its body frame, drawn along the plan (`footprint` is a flat list
    /// `x0, y0, x1, y1, ...`; empty: not drawn). The daemon plans with its scenario's own.
    pub footprint: Vec<[f64; 2]>,
    /// A FollowPath goal whose robot has been held this long ends aborted, seconds.
    pub abort_after_s: f64,
    /// The daemon's scheme to switch to (`pmm-commu`, `obca`, `rda`, `rda-commu`, `cld`); empty:
    /// the daemon's own.
    pub scheme: String,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            prefix: "cldnav".into(),
            node_name: "cldnav_bridge".into(),
            domain_id: 0,
            frame_id: "map".into(),
            base_frame: "base_link".into(),
            laser_frame: "base_scan".into(),
            laser_pose: [0.0; 3],
            topics: Topics::default(),
            cmd_vel_stamped: false,
            cmd_rate_hz: 20.0,
            replan_rate_hz: 5.0,
            plan_step_s: 0.2,
            plan_timeout_s: 0.5,
            odom_timeout_s: 0.5,
            stalled_grace_s: 5.0,
            map_file: String::new(),
            range_sigma: 0.01,
            footprint: vec![[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]],
            abort_after_s: 10.0,
            scheme: String::new(),
        }
    }
}

/// A setting that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("setting `{name}`: {why}")]
pub struct SettingsError {
    /// The setting's (parameter's) name.
    pub name: String,
    /// Why.
    pub why: String,
}

fn error(name: &str, why: impl Into<String>) -> SettingsError {
    SettingsError { name: name.into(), why: why.into() }
}

/// The schemes a `scheme` setting may name.
pub const SCHEMES: [&str; 5] = ["pmm-commu", "obca", "rda", "rda-commu", "cld"];

/// Parameters applied at start only.
const AT_START: [&str; 16] = [
    "prefix",
    "frame_id",
    "node_name",
    "domain_id",
    "odom_topic",
    "scan_topic",
    "goal_topic",
    "path_topic",
    "obstacles_topic",
    "cmd_vel_topic",
    "local_plan_topic",
    "markers_topic",
    "diagnostics_topic",
    "follow_path_action",
    "cmd_vel_stamped",
    "map_file",
];

impl Settings {
    /// Refuses settings the bridge cannot run with.
    pub fn validate(&self) -> Result<(), SettingsError> {
        for (name, value, low, high) in [
            ("cmd_rate_hz", self.cmd_rate_hz, 0.1, 1000.0),
            ("replan_rate_hz", self.replan_rate_hz, 0.1, 100.0),
            ("plan_step_s", self.plan_step_s, 0.001, 10.0),
            ("plan_timeout_s", self.plan_timeout_s, 0.01, 60.0),
            ("odom_timeout_s", self.odom_timeout_s, 0.01, 60.0),
            ("stalled_grace_s", self.stalled_grace_s, 0.0, 3600.0),
            ("abort_after_s", self.abort_after_s, 0.0, 3600.0),
            ("range_sigma", self.range_sigma, 1e-4, 1.0),
        ] {
            if !(value >= low && value <= high) {
                return Err(error(name, format!("{value} is not in [{low}, {high}]")));
            }
        }
        // RustDDS's ports are 7400 + 250 domain + ...: 232 is the last domain that fits.
        if self.domain_id > 232 {
            return Err(error("domain_id", format!("{} is not in [0, 232]", self.domain_id)));
        }
        if self.laser_pose.iter().any(|v| !v.is_finite() || v.abs() > 100.0) {
            return Err(error("laser_pose", "three finite numbers (x, y, yaw), each within 100"));
        }
        for (name, frame) in
            [("frame_id", &self.frame_id), ("base_frame", &self.base_frame), ("laser_frame", &self.laser_frame)]
        {
            if frame.is_empty() {
                return Err(error(name, "a frame name, not empty"));
            }
        }
        if !self.scheme.is_empty() && !SCHEMES.contains(&self.scheme.as_str()) {
            return Err(error("scheme", format!("`{}` is none of {}", self.scheme, SCHEMES.join(", "))));
        }
        Ok(())
    }

    /// The parameters to declare, with their current values.
    pub fn parameters(&self) -> Vec<(&'static str, ParameterValue)> {
        use ParameterValue::{Boolean, Double, DoubleArray, Integer, String as Text};
        let t = &self.topics;
        vec![
            ("prefix", Text(self.prefix.clone())),
            ("node_name", Text(self.node_name.clone())),
            ("domain_id", Integer(i64::from(self.domain_id))),
            ("frame_id", Text(self.frame_id.clone())),
            ("base_frame", Text(self.base_frame.clone())),
            ("laser_frame", Text(self.laser_frame.clone())),
            ("laser_pose", DoubleArray(self.laser_pose.to_vec())),
            ("odom_topic", Text(t.odom.clone())),
            ("scan_topic", Text(t.scan.clone())),
            ("goal_topic", Text(t.goal.clone())),
            ("path_topic", Text(t.path.clone())),
            ("obstacles_topic", Text(t.obstacles.clone())),
            ("cmd_vel_topic", Text(t.cmd_vel.clone())),
            ("local_plan_topic", Text(t.local_plan.clone())),
            ("markers_topic", Text(t.markers.clone())),
            ("diagnostics_topic", Text(t.diagnostics.clone())),
            ("follow_path_action", Text(t.follow_path.clone())),
            ("cmd_vel_stamped", Boolean(self.cmd_vel_stamped)),
            ("cmd_rate_hz", Double(self.cmd_rate_hz)),
            ("replan_rate_hz", Double(self.replan_rate_hz)),
            ("plan_step_s", Double(self.plan_step_s)),
            ("plan_timeout_s", Double(self.plan_timeout_s)),
            ("odom_timeout_s", Double(self.odom_timeout_s)),
            ("stalled_grace_s", Double(self.stalled_grace_s)),
            ("map_file", Text(self.map_file.clone())),
            ("range_sigma", Double(self.range_sigma)),
            ("footprint", DoubleArray(self.footprint.iter().flatten().copied().collect())),
            ("abort_after_s", Double(self.abort_after_s)),
            ("scheme", Text(self.scheme.clone())),
        ]
    }

    /// These settings with parameter `name` set to `value` (checked: the type, the range, and
    /// that a start-only parameter keeps its value).
    pub fn with(&self, name: &str, value: &ParameterValue) -> Result<Self, SettingsError> {
        let mut s = self.clone();
        let current = self.parameters().into_iter().find(|(n, _)| *n == name).map(|(_, v)| v);
        let Some(current) = current else { return Err(error(name, "no such parameter")) };
        if AT_START.contains(&name) {
            return if &current == value {
                Ok(s)
            } else {
                Err(error(name, "takes effect at start only: restart the bridge"))
            };
        }
        let kind = || error(name, format!("wrong type: {value:?}, want one like {current:?}"));
        match (name, value) {
            ("base_frame", ParameterValue::String(v)) => s.base_frame = v.clone(),
            ("laser_frame", ParameterValue::String(v)) => s.laser_frame = v.clone(),
            ("scheme", ParameterValue::String(v)) => s.scheme = v.clone(),
            ("laser_pose", ParameterValue::DoubleArray(v)) => {
                s.laser_pose = v.as_slice().try_into().map_err(|_| error(name, "three numbers (x, y, yaw)"))?
            }
            ("footprint", ParameterValue::DoubleArray(v)) => {
                s.footprint = footprint(v).map_err(|why| error(name, why))?
            }
            (_, ParameterValue::Double(v)) => *s.number_mut(name).ok_or_else(kind)? = *v,
            _ => return Err(kind()),
        }
        s.validate()?;
        Ok(s)
    }

    fn number_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "cmd_rate_hz" => &mut self.cmd_rate_hz,
            "replan_rate_hz" => &mut self.replan_rate_hz,
            "plan_step_s" => &mut self.plan_step_s,
            "plan_timeout_s" => &mut self.plan_timeout_s,
            "odom_timeout_s" => &mut self.odom_timeout_s,
            "stalled_grace_s" => &mut self.stalled_grace_s,
            "range_sigma" => &mut self.range_sigma,
            "abort_after_s" => &mut self.abort_after_s,
            _ => return None,
        })
    }
}

/// A footprint from a flat list of coordinates: an even count, finite, empty or 3 to 16 vertices.
pub fn footprint(flat: &[f64]) -> Result<Vec<[f64; 2]>, String> {
    let n = flat.len() / 2;
    if !flat.len().is_multiple_of(2) || !(n == 0 || (3..=16).contains(&n)) || flat.iter().any(|v| !v.is_finite()) {
        return Err("a flat list x0, y0, x1, y1, ... of 3 to 16 finite vertices (or empty)".into());
    }
    Ok(flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_name_the_topics_a_ros_user_expects() {
        let s = Settings::default();
        s.validate().unwrap();
        assert_eq!((s.topics.odom.as_str(), s.topics.cmd_vel.as_str()), ("/odom", "/cmd_vel"));
        let names: Vec<&str> = s.parameters().iter().map(|(n, _)| *n).collect();
        for n in AT_START {
            assert!(names.contains(&n), "{n}");
        }
    }

    #[test]
    fn live_parameters_change_and_start_only_ones_refuse_with_a_reason() {
        let s = Settings::default();
        let t = s.with("cmd_rate_hz", &ParameterValue::Double(50.0)).unwrap();
        assert_eq!(t.cmd_rate_hz, 50.0);
        let t = s.with("laser_pose", &ParameterValue::DoubleArray(vec![0.2, 0.0, 0.1])).unwrap();
        assert_eq!(t.laser_pose, [0.2, 0.0, 0.1]);
        assert!(s.with("laser_pose", &ParameterValue::DoubleArray(vec![0.2])).is_err());
        let e = s.with("cmd_rate_hz", &ParameterValue::Double(-1.0)).unwrap_err();
        assert!(e.why.contains("not in"), "{e}");
        let e = s.with("cmd_rate_hz", &ParameterValue::Integer(5)).unwrap_err();
        assert!(e.why.contains("wrong type"), "{e}");
        let e = s.with("odom_topic", &ParameterValue::String("/other".into())).unwrap_err();
        assert!(e.why.contains("at start only"), "{e}");
        assert!(s.with("odom_topic", &ParameterValue::String("/odom".into())).is_ok());
        assert!(s.with("scheme", &ParameterValue::String("teb".into())).is_err());
        assert!(s.with("nonexistent", &ParameterValue::Double(1.0)).is_err());
    }
}
