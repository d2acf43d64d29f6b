//! The one fixed frame: every pose and obstacle the bridge takes must be in it (there is no tf
//! here), and the scan must come from the laser frame it was told of.

use thiserror::Error;

/// A message in another frame than the one the bridge works in.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error(
    "{what} is in frame `{got}`, the bridge works in `{want}` (no tf: publish it in `{want}` or set the parameter)"
)]
pub struct FrameError {
    /// Which message (`odometry`, `goal_pose`, ...).
    pub what: &'static str,
    /// Its frame.
    pub got: String,
    /// The frame expected.
    pub want: String,
}

/// Refuses `got` unless it is `want`.
pub fn check_frame(what: &'static str, got: &str, want: &str) -> Result<(), FrameError> {
    if got == want {
        Ok(())
    } else {
        Err(FrameError { what, got: got.to_string(), want: want.to_string() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_in_another_frame_names_both_frames() {
        assert!(check_frame("odometry", "map", "map").is_ok());
        let e = check_frame("odometry", "odom", "map").unwrap_err();
        let text = e.to_string();
        assert!(text.contains("`odom`") && text.contains("`map`") && text.starts_with("odometry"), "{text}");
    }
}
