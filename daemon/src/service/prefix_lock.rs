//! Exactly one daemon per prefix: an exclusive advisory lock (`flock`) on a file named for the
//! prefix, taken before anything else the daemon creates. The kernel releases it when the
//! process ends however it ends, so a crash never blocks a restart, and two daemons started at
//! the same instant cannot both hold it (iceoryx2's node list, checked after each creates its
//! node, could not tell two simultaneous starts apart).
//!
//! The file is `/tmp/cldnav-<prefix>.lock` (the prefix's bytes outside `[A-Za-z0-9_.-]` written
//! as `%XX`), in the fixed directory iceoryx2 keeps its own files under too, so that processes
//! with different `TMPDIR`s still meet. It holds the holder's process id, for the refusal
//! message and `--takeover`. It is opened without following a symbolic link and must be a
//! regular file: a link planted at its path is refused, never followed.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The directory of the lock files.
const LOCK_DIR: &str = "/tmp";

/// Why the prefix's lock file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// The lock file could not be opened, created or written.
    #[error("cannot use the prefix lock file {path}")]
    Io {
        /// The lock file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Something other than a regular file (a symbolic link, a directory) stands at the path.
    #[error("the prefix lock file {path} is not a regular file (a symbolic link?); remove it")]
    NotARegularFile {
        /// The lock file.
        path: PathBuf,
    },
}

/// The lock of one prefix, held while this value lives.
#[derive(Debug)]
pub(crate) struct PrefixLock {
    _file: File,
}

/// What [`PrefixLock::try_take`] found.
pub(crate) enum Attempt {
    /// The lock is this process's now.
    Taken(PrefixLock),
    /// Another process holds it; its process id when it has written it yet.
    Held(Option<i32>),
}

/// The lock file of `prefix`.
pub(crate) fn lock_path(prefix: &str) -> PathBuf {
    let mut name = String::from("cldnav-");
    for b in prefix.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'_' | b'.' | b'-') {
            name.push(char::from(b));
        } else {
            name.push_str(&format!("%{b:02X}"));
        }
    }
    name.push_str(".lock");
    Path::new(LOCK_DIR).join(name)
}

impl PrefixLock {
    /// Takes the lock of `prefix` if no other process holds it, and writes this process's id
    /// into the file.
    pub(crate) fn try_take(prefix: &str) -> Result<Attempt, LockError> {
        let path = lock_path(prefix);
        let io = |source| LockError::Io { path: path.clone(), source };
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .mode(0o644)
            .custom_flags(libc::O_NOFOLLOW)
            .open(&path)
            .map_err(|e| match e.raw_os_error() {
                Some(libc::ELOOP) => LockError::NotARegularFile { path: path.clone() },
                _ => io(e),
            })?;
        if !file.metadata().map_err(io)?.is_file() {
            return Err(LockError::NotARegularFile { path });
        }
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => return Ok(Attempt::Held(holder(&mut file))),
            Err(TryLockError::Error(e)) => return Err(io(e)),
        }
        file.set_len(0).map_err(io)?;
        file.rewind().map_err(io)?;
        writeln!(file, "{}", std::process::id()).map_err(io)?;
        Ok(Attempt::Taken(PrefixLock { _file: file }))
    }

    /// Takes the lock of `prefix`, waiting up to `within` for its holder to end; `None` when it
    /// is still held then.
    pub(crate) fn take_within(prefix: &str, within: Duration) -> Result<Option<PrefixLock>, LockError> {
        let deadline = Instant::now() + within;
        loop {
            if let Attempt::Taken(lock) = Self::try_take(prefix)? {
                return Ok(Some(lock));
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// The process id the holder wrote, if it has yet (it writes it right after taking the lock).
fn holder(file: &mut File) -> Option<i32> {
    let mut text = String::new();
    file.rewind().ok()?;
    file.take(32).read_to_string(&mut text).ok()?;
    text.trim().parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unique(tag: &str) -> String {
        format!("cldnav-lock-test-{tag}-{}", std::process::id())
    }

    #[test]
    fn a_prefix_is_held_by_one_lock_at_a_time_and_freed_with_it() {
        let prefix = unique("one");
        let Attempt::Taken(lock) = PrefixLock::try_take(&prefix).unwrap() else { panic!("free at first") };
        match PrefixLock::try_take(&prefix).unwrap() {
            Attempt::Held(pid) => assert_eq!(pid, Some(std::process::id() as i32), "the holder's id"),
            Attempt::Taken(_) => panic!("a second lock on a held prefix"),
        }
        drop(lock);
        assert!(matches!(PrefixLock::try_take(&prefix).unwrap(), Attempt::Taken(_)), "free again");
        let _ = std::fs::remove_file(lock_path(&prefix));
    }

    #[test]
    fn a_symbolic_link_at_the_lock_path_is_refused_and_its_target_untouched() {
        let prefix = unique("link");
        let target = std::env::temp_dir().join(format!("{prefix}-target"));
        std::fs::write(&target, b"precious").unwrap();
        let path = lock_path(&prefix);
        let _ = std::fs::remove_file(&path);
        std::os::unix::fs::symlink(&target, &path).unwrap();
        assert!(matches!(PrefixLock::try_take(&prefix), Err(LockError::NotARegularFile { .. })));
        assert_eq!(std::fs::read(&target).unwrap(), b"precious");
        let _ = std::fs::remove_file(&path);
        let _ = std::fs::remove_file(&target);
    }

    #[test]
    fn lock_file_names_keep_prefixes_apart() {
        assert_eq!(lock_path("cldnav"), Path::new("/tmp/cldnav-cldnav.lock"));
        assert_eq!(lock_path("a/b"), Path::new("/tmp/cldnav-a%2Fb.lock"));
        assert_ne!(lock_path("a/b"), lock_path("a_b"));
        assert_ne!(lock_path("a%2Fb"), lock_path("a/b"), "a literal percent is encoded too");
    }
}
