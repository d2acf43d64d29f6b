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

/// Runs `cldnav demo` with `args` and `--out OUT`, and returns the text of OUT/summary.json with
/// its JSON; panics with the demo's output when it wrote none.
pub fn demo_summary(args: &[&str], out: &std::path::Path) -> (String, serde_json::Value) {
    let output = run(&[&["demo"], args, &["--out", out.to_str().expect("utf-8")]].concat());
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap_or_else(|e| {
        panic!(
            "no summary.json ({e}): {}\n{}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        )
    });
    let summary = serde_json::from_str(&text).expect("summary.json is JSON");
    (text, summary)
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

/// A small seeded random generator (SplitMix64) for the hostile-input tests: reproducible from
/// its seed, no dependency.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform number in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// A uniform integer in `0..n` (`n > 0`).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }

    /// Fills `bytes` with random bytes.
    pub fn fill(&mut self, bytes: &mut [u8]) {
        for chunk in bytes.chunks_mut(8) {
            let v = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&v[..chunk.len()]);
        }
    }

    /// Overwrites every byte of `value` with random bytes.
    ///
    /// # Safety
    /// Every bit pattern must be a valid `T` (plain integers and floats, as the `#[repr(C)]`
    /// wire types are).
    pub unsafe fn scramble<T: Copy>(&mut self, value: &mut T) {
        // SAFETY: `value` is a valid, exclusive reference to `size_of::<T>()` bytes, and the
        // caller guarantees any bit pattern is a valid `T`.
        let bytes = unsafe { std::slice::from_raw_parts_mut((value as *mut T).cast::<u8>(), std::mem::size_of::<T>()) };
        self.fill(bytes);
    }
}
