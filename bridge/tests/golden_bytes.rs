//! The bridge's CDR encoding of every message type it uses, against the bytes rclpy (Fast DDS's
//! typesupport, from the ROS 2 Kilted wheels) makes of the same values. nav2_msgs and
//! costmap_converter_msgs have no wheel: FollowPath's result and feedback are checked against
//! bytes written out from the `.action` file instead.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use cldnav_bridge::cdr::payload;
use cldnav_bridge::msg::builtin_interfaces::{Duration, Time};
use cldnav_bridge::msg::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use cldnav_bridge::msg::geometry_msgs::*;
use cldnav_bridge::msg::nav2_msgs::{FollowPathFeedback, FollowPathResult};
use cldnav_bridge::msg::nav_msgs::{Odometry, Path};
use cldnav_bridge::msg::sensor_msgs::LaserScan;
use cldnav_bridge::msg::std_msgs::{ColorRGBA, Header};
use cldnav_bridge::msg::visualization_msgs::{Marker, MarkerArray, UVCoordinate};
use serde::Serialize;
use serde_json::{json, Value};

struct Case {
    kind: &'static str,
    value: Value,
    bytes: Vec<u8>,
}

fn case<M: Serialize>(kind: &'static str, m: &M) -> Case {
    Case { kind, value: serde_json::to_value(m).expect("json"), bytes: payload(m).expect("cdr") }
}

fn header(frame: &str) -> Header {
    Header { stamp: Time { sec: 1_766_300_000, nanosec: 123_456_789 }, frame_id: frame.into() }
}

fn pose(x: f64, y: f64, yaw: f64) -> Pose {
    Pose { position: Point { x, y, z: -0.25 }, orientation: Quaternion::from_yaw(yaw) }
}

fn covariance(scale: f64) -> [f64; 36] {
    std::array::from_fn(|i| scale * (i as f64 - 17.5))
}

fn cases() -> Vec<Case> {
    let twist = Twist { linear: Vector3 { x: 0.75, y: -0.5, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: -1.25 } };
    let stamped = |frame: &str, p: Pose| PoseStamped { header: header(frame), pose: p };
    let odom = Odometry {
        header: header("map"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance { pose: pose(1.5, -2.0, 0.7), covariance: covariance(0.01) },
        twist: TwistWithCovariance { twist, covariance: covariance(-0.02) },
    };
    let path = Path {
        header: header("map"),
        poses: vec![
            stamped("map", pose(0.0, 1.0, 0.1)),
            stamped("", pose(2.0, 3.0, -2.0)),
            stamped("odom_x", pose(4.0, 5.0, 3.0)),
        ],
    };
    let scan = LaserScan {
        header: header("base_scan"),
        angle_min: -3.1,
        angle_max: 3.1,
        angle_increment: 0.0087,
        time_increment: 1e-5,
        scan_time: 0.1,
        range_min: 0.05,
        range_max: 30.0,
        ranges: vec![1.0, 2.5, 29.9, 0.06, 7.25],
        intensities: vec![],
    };
    let marker = Marker {
        header: header("map"),
        ns: "footprint".into(),
        id: 3,
        kind: Marker::LINE_LIST,
        action: Marker::ADD,
        pose: pose(0.0, 0.0, 0.0),
        scale: Vector3 { x: 0.03, y: 0.0, z: 0.0 },
        color: ColorRGBA { r: 0.1, g: 0.8, b: 0.3, a: 1.0 },
        lifetime: Duration { sec: 1, nanosec: 500 },
        frame_locked: true,
        points: vec![Point { x: 1.0, y: 2.0, z: 0.0 }, Point { x: 3.0, y: 4.0, z: 0.0 }],
        colors: vec![ColorRGBA { r: 1.0, g: 0.0, b: 0.0, a: 0.5 }],
        uv_coordinates: vec![UVCoordinate { u: 0.5, v: 0.25 }],
        text: "abc".into(),
        ..Marker::default()
    };
    let status = DiagnosticStatus {
        level: DiagnosticStatus::WARN,
        name: "cldnav: plan".into(),
        message: "escape".into(),
        hardware_id: "cldnav".into(),
        values: vec![
            KeyValue { key: "status".into(), value: "escape".into() },
            KeyValue { key: "k".into(), value: String::new() },
        ],
    };
    vec![
        case("builtin_interfaces/msg/Time", &Time { sec: 7, nanosec: 9 }),
        case("std_msgs/msg/Header", &header("map")),
        case("geometry_msgs/msg/Vector3", &Vector3 { x: 1.0, y: 2.0, z: 3.0 }),
        case("geometry_msgs/msg/Point32", &Point32 { x: 1.5, y: -2.5, z: 0.0 }),
        case("geometry_msgs/msg/Twist", &twist),
        case("geometry_msgs/msg/TwistStamped", &TwistStamped { header: header("base_link"), twist }),
        case("geometry_msgs/msg/Pose", &pose(1.0, 2.0, 0.3)),
        case("geometry_msgs/msg/PoseStamped", &stamped("map", pose(5.0, -1.0, 2.0))),
        case("geometry_msgs/msg/PoseWithCovariance", &odom.pose),
        case("geometry_msgs/msg/TwistWithCovariance", &odom.twist),
        case(
            "geometry_msgs/msg/Polygon",
            &Polygon { points: vec![Point32 { x: 1.0, y: 2.0, z: 0.0 }, Point32 { x: -1.0, y: 0.5, z: 0.0 }] },
        ),
        case("nav_msgs/msg/Odometry", &odom),
        case("nav_msgs/msg/Path", &path),
        case("nav_msgs/msg/Path", &Path { header: header("m"), poses: vec![] }),
        case("sensor_msgs/msg/LaserScan", &scan),
        case("visualization_msgs/msg/Marker", &marker),
        case(
            "visualization_msgs/msg/MarkerArray",
            &MarkerArray { markers: vec![marker.clone(), Marker { ns: "p".into(), ..marker }] },
        ),
        case("diagnostic_msgs/msg/DiagnosticStatus", &status),
        case(
            "diagnostic_msgs/msg/DiagnosticArray",
            &DiagnosticArray { header: header(""), status: vec![status.clone(), status] },
        ),
    ]
}

/// rclpy's bytes for each case, through `golden.py`.
fn rclpy_bytes(cases: &[Case]) -> Vec<Vec<u8>> {
    let input: Vec<Value> = cases.iter().map(|c| json!({ "type": c.kind, "value": c.value })).collect();
    let mut child = Command::new(common::ros_python())
        .arg(common::ros_dir().join("golden.py"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("golden.py starts");
    child.stdin.take().expect("stdin").write_all(Value::Array(input).to_string().as_bytes()).expect("input written");
    let out = child.wait_with_output().expect("golden.py ends");
    assert!(out.status.success(), "golden.py failed: {}", String::from_utf8_lossy(&out.stderr));
    let hex: Vec<String> = serde_json::from_slice(&out.stdout).expect("a JSON list of hex strings");
    hex.iter()
        .map(|h| (0..h.len()).step_by(2).map(|i| u8::from_str_radix(&h[i..i + 2], 16).expect("hex")).collect())
        .collect()
}

#[test]
fn every_message_type_encodes_as_rclpy_encodes_it() {
    let cases = cases();
    let golden = rclpy_bytes(&cases);
    assert_eq!(golden.len(), cases.len());
    for (c, g) in cases.iter().zip(&golden) {
        // rclpy sizes a message without strings or sequences to a multiple of 4 (Fast DDS's
        // fixed type size); those bytes are not part of the message.
        let tail = g.get(c.bytes.len()..).unwrap_or(&[]);
        assert!(
            g.starts_with(&c.bytes) && tail.len() < 4 && tail.iter().all(|b| *b == 0),
            "{}: bridge {} bytes, rclpy {} bytes\nbridge {:02x?}\nrclpy  {:02x?}",
            c.kind,
            c.bytes.len(),
            g.len(),
            c.bytes,
            g
        );
    }
}

#[test]
fn follow_path_result_and_feedback_are_laid_out_as_the_action_file_says() {
    // std_msgs/Empty result (one octet), uint16 error_code (aligned to 2), string error_msg
    // (aligned to 4: length with the NUL, the bytes, the NUL).
    let r = payload(&FollowPathResult::with(FollowPathResult::INVALID_PATH, "bad")).unwrap();
    assert_eq!(r, [0, 1, 0, 0, 0, 0, 103, 0, 4, 0, 0, 0, b'b', b'a', b'd', 0]);
    // float32 distance_to_goal, float32 speed.
    let f = payload(&FollowPathFeedback { distance_to_goal: 1.5, speed: -0.25 }).unwrap();
    let mut want = vec![0, 1, 0, 0];
    want.extend_from_slice(&1.5f32.to_le_bytes());
    want.extend_from_slice(&(-0.25f32).to_le_bytes());
    assert_eq!(f, want);
}
