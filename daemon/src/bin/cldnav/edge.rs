//! The binary's edge: standard output, files, the environment.
//!
//! Standard output is written with explicit `write!`s to one locked handle, never `println!`:
//! when the reader goes away (`cldnav solve --json | head -c 10`), the write fails with
//! `BrokenPipe`, the error travels up like any other and `main` ends quietly with
//! [`BROKEN_PIPE_EXIT`]. We do not reset SIGPIPE to its default instead: being killed by the
//! signal would skip every destructor, so a `sim --trace ... | head` or a daemon would leave its
//! MCAP trace unfinished and unindexed, and it would need `unsafe` libc calls besides.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use cldnav::scenario::Scenario;

/// Exit code after standard output's reader went away: 128 + SIGPIPE, what a shell reports for a
/// process the signal ended, so pipelines under `set -o pipefail` see the usual number.
pub const BROKEN_PIPE_EXIT: u8 = 141;

/// Standard output, locked for the whole command.
pub fn stdout() -> io::StdoutLock<'static> {
    io::stdout().lock()
}

/// Flushes standard output (a failure here, such as a closed pipe, is an error like any write's).
pub fn flush(out: &mut dyn Write) -> Result<()> {
    out.flush().context("writing to standard output")
}

/// Whether the error is a write into a pipe whose reader has gone away.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.downcast_ref::<io::Error>().is_some_and(|io| io.kind() == io::ErrorKind::BrokenPipe))
}

/// Loads a scenario file or a built-in scenario by name.
pub fn load(scenario: &str) -> Result<Scenario> {
    Scenario::load(scenario).with_context(|| format!("loading scenario \"{scenario}\""))
}

/// Reads a text file.
pub fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
}

/// Writes a text file.
pub fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// `CLDNAV_DUMP_PROGRAMS`: a directory that receives every conic program solved, in Clarabel's
/// JSON format (read here, at the binary's edge; the planner reads no environment).
pub fn program_dump_dir() -> Option<PathBuf> {
    std::env::var_os("CLDNAV_DUMP_PROGRAMS").map(PathBuf::from)
}
