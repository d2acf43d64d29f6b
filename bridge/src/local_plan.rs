//! The local plan out: the plan's states as a `nav_msgs/Path`, each pose stamped with the time
//! it is planned for.

use crate::msg::geometry_msgs::{Pose, PoseStamped, Quaternion};
use crate::msg::nav_msgs::Path;
use crate::msg::std_msgs::Header;

/// The path through `states`, state `k` stamped `answered_ns + k T0`, in `frame`.
pub fn local_plan(states: &[[f64; 3]], answered_ns: u64, step_s: f64, frame: &str) -> Path {
    let poses = states
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let at = answered_ns.saturating_add((k as f64 * step_s * 1e9) as u64);
            let mut pose = Pose { orientation: Quaternion::from_yaw(s[2]), ..Pose::default() };
            (pose.position.x, pose.position.y) = (s[0], s[1]);
            PoseStamped { header: Header::at(at, frame), pose }
        })
        .collect();
    Path { header: Header::at(answered_ns, frame), poses }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_state_is_a_pose_stamped_at_its_step() {
        let p = local_plan(&[[1.0, 2.0, 0.0], [1.2, 2.0, 0.5]], 10_000_000_000, 0.2, "map");
        assert_eq!(p.poses.len(), 2);
        assert_eq!(p.poses[1].header.stamp.to_ns(), Some(10_200_000_000));
        assert_eq!(p.poses[1].pose.position.x, 1.2);
        assert!((p.poses[1].pose.orientation.yaw().unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(p.header.frame_id, "map");
    }
}
