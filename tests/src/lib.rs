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
