//! `cldnav solve --json | head -c 10`: a reader that closes standard output early ends the
//! command quietly, with the broken-pipe exit code and no panic.
#![cfg(target_os = "linux")]

use std::io::Read;
use std::os::fd::AsRawFd;
use std::process::{Command, Stdio};

use cldnav_tests::{cldnav_bin, FACTORY_TOML};

extern "C" {
    fn fcntl(fd: i32, cmd: i32, ...) -> i32;
}

/// Linux's `F_SETPIPE_SZ`: sets a pipe's capacity (rounded up to a page).
const F_SETPIPE_SZ: i32 = 1031;

/// The pipe holds one page, the plan's JSON (horizon 40: several kB of numbers) does not fit, so
/// cldnav is still writing when the reader goes away, whatever the timing: the write fails with
/// EPIPE instead of landing in the pipe's buffer.
#[test]
fn a_reader_that_closes_after_ten_bytes_ends_solve_quietly() {
    let dir = std::env::temp_dir().join(format!("cldnav-cli-pipe-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("h40.toml");
    assert_eq!(FACTORY_TOML.matches("horizon = 20").count(), 1);
    std::fs::write(&scenario, FACTORY_TOML.replacen("horizon = 20", "horizon = 40", 1)).unwrap();
    let (mut reader, writer) = std::io::pipe().unwrap();
    // SAFETY: fcntl on a pipe descriptor this test owns; F_SETPIPE_SZ takes an int argument.
    let capacity = unsafe { fcntl(writer.as_raw_fd(), F_SETPIPE_SZ, 4096) };
    assert!((4096..8192).contains(&capacity), "pipe capacity {capacity}");
    let mut command = Command::new(cldnav_bin());
    command.args(["solve", "--json", "--scenario", scenario.to_str().unwrap()]).stdout(writer).stderr(Stdio::piped());
    let child = command.spawn().expect("cldnav runs");
    drop(command); // our copy of the pipe's write end
    let mut head = [0u8; 10];
    reader.read_exact(&mut head).unwrap();
    drop(reader);
    let out = child.wait_with_output().unwrap();
    assert_eq!(head[0], b'{', "the JSON's start: {:?}", String::from_utf8_lossy(&head));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.trim().is_empty(), "quietly: {err}");
    assert!(!out.status.success());
    assert_eq!(out.status.code(), Some(141), "128 + SIGPIPE");
}
