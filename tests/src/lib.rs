//! Cross-process tests for cldnav: the built `cldnav` binary is driven as a separate process.
//! This library only finds the binary and runs it.
#![deny(missing_docs)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Path of the `cldnav` binary built beside the running test executable
/// (`target/<profile>/cldnav`). `cargo test --workspace` builds it (the daemon crate has
/// integration tests, so cargo builds its binaries first).
pub fn cldnav_bin() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let profile_dir = exe.parent().and_then(|deps| deps.parent()).expect("target/<profile>/deps/<test>");
    let bin = profile_dir.join(format!("cldnav{}", std::env::consts::EXE_SUFFIX));
    assert!(
        bin.exists(),
        "{} is missing: build it first (cargo build -p cldnav, or cargo test --workspace)",
        bin.display()
    );
    bin
}

/// Runs `cldnav` with `args` and returns its output.
pub fn run(args: &[&str]) -> Output {
    Command::new(cldnav_bin()).args(args).output().expect("cldnav runs")
}

/// The built-in factory scenario's TOML text, for tests that derive broken variants of it.
pub const FACTORY_TOML: &str = include_str!("../../daemon/scenarios/factory.toml");

/// Path of a built example of the workspace (`target/<profile>/examples/<name>`).
pub fn example_bin(name: &str) -> PathBuf {
    let bin = cldnav_bin()
        .parent()
        .expect("profile dir")
        .join("examples")
        .join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(bin.exists(), "{} is missing: cargo test --workspace builds the examples", bin.display());
    bin
}

/// A daemon process under a prefix of its own; stopped (SIGINT, then SIGKILL) when dropped.
pub struct Daemon {
    /// The child process.
    pub child: std::process::Child,
    /// Its service prefix.
    pub prefix: String,
}

/// A prefix no other test (or test run) uses: iceoryx2 services are machine-wide.
pub fn unique_prefix(test: &str) -> String {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    format!("cldnav-test-{}-{test}-{nanos}", std::process::id())
}

impl Daemon {
    /// Starts `cldnav daemon --scenario factory --prefix <prefix>` (logs to stderr at warn).
    pub fn start(prefix: &str) -> Self {
        Self::start_with(prefix, &[])
    }

    /// Starts the daemon with extra arguments.
    pub fn start_with(prefix: &str, extra: &[&str]) -> Self {
        let child = Command::new(cldnav_bin())
            .args(["daemon", "--scenario", "factory", "--prefix", prefix, "--log-level", "warn"])
            .args(extra)
            .spawn()
            .expect("cldnav daemon starts");
        Self { child, prefix: prefix.to_string() }
    }

    /// Sends SIGKILL and reaps the process.
    pub fn kill_hard(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Sends SIGINT and waits for a clean exit; returns whether it exited successfully.
    pub fn stop(&mut self) -> bool {
        let _ = Command::new("kill").args(["-INT", &self.child.id().to_string()]).status();
        for _ in 0..100 {
            if let Ok(Some(status)) = self.child.try_wait() {
                return status.success();
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        self.kill_hard();
        false
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            self.stop();
        }
    }
}
