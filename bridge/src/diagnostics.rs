//! The plan's status out as `diagnostic_msgs/DiagnosticArray`: one status `cldnav: plan` whose
//! level a robot's monitors act on, its message the status and why the robot is held, and the
//! details as key-value pairs.

use cldnav_schema::PlanStatusCode;

use crate::command::{Command, HeldPlan};
use crate::latency::{AddedLatency, Part};
use crate::msg::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use crate::msg::std_msgs::Header;

/// Why the robot is held when no route was given: idle, not a fault.
pub const IDLE: &str = "no goal or path yet";

/// Counters the bridge keeps, reported with every status.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Counters {
    /// Plans received.
    pub plans: u64,
    /// States sent.
    pub states: u64,
    /// Scans turned into obstacles.
    pub scans: u64,
    /// Obstacle sets sent.
    pub obstacle_sets: u64,
    /// Obstacles that did not fit the wire.
    pub obstacles_dropped: u64,
    /// Input messages refused (frames, numbers), since start.
    pub refused_inputs: u64,
    /// The last refusal's text.
    pub last_refusal: String,
}

/// The level for a plan's status and the command sent.
fn level(plan: Option<&HeldPlan>, command: &Command) -> u8 {
    match plan.and_then(|p| p.status) {
        _ if command.held.as_deref() == Some(IDLE) => DiagnosticStatus::OK,
        _ if command.held.is_some() => DiagnosticStatus::ERROR,
        Some(PlanStatusCode::Ok) => DiagnosticStatus::OK,
        _ => DiagnosticStatus::WARN,
    }
}

/// The diagnostic array for the newest plan, the command now sent and the counters.
pub fn diagnostics(
    header: Header,
    prefix: &str,
    plan: Option<&HeldPlan>,
    command: &Command,
    c: &Counters,
    latency: &AddedLatency,
) -> DiagnosticArray {
    let status = plan.map_or("none", HeldPlan::status_name);
    let message = match &command.held {
        Some(why) => format!("{status}; robot held: {why}"),
        None => status.to_string(),
    };
    let kv = |key: &str, value: String| KeyValue { key: key.into(), value };
    let mut values = vec![
        kv("status", status.into()),
        kv("progress", plan.and_then(|p| p.progress).map_or("unknown", |p| p.name()).into()),
        kv("reason", plan.map(|p| p.reason.clone()).unwrap_or_default()),
        kv("held", command.held.clone().unwrap_or_default()),
        kv("cmd_v", format!("{:.3}", command.control[0])),
        kv("cmd_omega", format!("{:.3}", command.control[1])),
        kv("solve_ms", plan.map_or(String::new(), |p| format!("{:.2}", p.solve_us as f64 * 1e-3))),
    ];
    for (key, n) in [
        ("plans", c.plans),
        ("states", c.states),
        ("scans", c.scans),
        ("obstacle_sets", c.obstacle_sets),
        ("obstacles_dropped", c.obstacles_dropped),
        ("refused_inputs", c.refused_inputs),
    ] {
        values.push(kv(key, n.to_string()));
    }
    values.push(kv("last_refusal", c.last_refusal.clone()));
    for (key, q) in [("added_latency_p50_us", 0.5), ("added_latency_p99_us", 0.99)] {
        values.push(kv(key, latency.quantile(Part::Total, q).map_or(String::new(), |v| format!("{v:.0}"))));
    }
    let status = DiagnosticStatus {
        level: level(plan, command),
        name: "cldnav: plan".into(),
        message,
        hardware_id: prefix.into(),
        values,
    };
    DiagnosticArray { header, status: vec![status] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_robot_is_an_error_that_says_why() {
        let held = Command::hold("no plan yet");
        let d =
            diagnostics(Header::at(1, "map"), "cldnav", None, &held, &Counters::default(), &AddedLatency::default());
        let s = &d.status[0];
        assert_eq!(s.level, DiagnosticStatus::ERROR);
        assert_eq!(s.message, "none; robot held: no plan yet");
        assert!(s.values.iter().any(|kv| kv.key == "held" && kv.value == "no plan yet"));
    }
}
