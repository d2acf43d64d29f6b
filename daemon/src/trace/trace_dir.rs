//! A trace directory: files named by their start time, each closed at a size or age limit, the
//! oldest removed beyond a total.
//!
//! Decisions:
//! - **Names**: `cldnav-YYYYMMDDTHHMMSS.mmmZ.mcap`, UTC, so that name order is time order (with
//!   `-1`, `-2`, ... when two files start in the same millisecond). Readers take a directory's
//!   files in that order ([`trace_files`], following symbolic links); only names of that form
//!   are read or removed, so other files in the directory are left alone. One writer per
//!   directory, held by an exclusive `flock` on `.cldnav-trace.lock` ([`DirLock`]): retention
//!   counts every trace file there, and would remove another writer's.
//! - **Limits are checked after every record** (the size grows chunk by chunk, as the MCAP
//!   writer closes them at 256 KiB before compression or once a second), so a file ends up to
//!   one chunk past its size limit, or a second past its age limit.
//! - **Retention** runs after each rotation: the oldest files go while the directory's closed
//!   trace files total more than `keep_bytes` less one file's size limit (the room the file just
//!   begun may fill), so the directory stays within `keep_bytes` plus one chunk. With an age
//!   limit alone the open file's size is not known ahead: the closed files are held to
//!   `keep_bytes`. The file being written is never removed.

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// When a file is closed and a new one begun, and how much the directory keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Rotation {
    /// Close a file once it holds this many bytes.
    pub max_bytes: Option<u64>,
    /// Close a file once it has been open this long.
    pub max_age: Option<Duration>,
    /// Remove the oldest files while the directory's trace files total more than this.
    pub keep_bytes: Option<u64>,
}

/// A [`Rotation`] setting refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RotationError {
    /// A limit of zero (or under the smallest useful size).
    #[error("{what} of {value} is too small (at least {least})")]
    TooSmall {
        /// Which limit.
        what: &'static str,
        /// As given.
        value: String,
        /// The least accepted.
        least: String,
    },
    /// Text that is neither a size nor a duration.
    #[error("\"{0}\" is neither a size (512MB, 2GiB) nor a duration (1h, 30min)")]
    Unreadable(String),
}

/// The smallest file size limit: about two compressed chunks.
pub const MIN_FILE_BYTES: u64 = 64 << 10;
/// The shortest file age limit.
pub const MIN_FILE_AGE: Duration = Duration::from_secs(10);

impl Rotation {
    /// Refuses limits too small to be meant: files under [`MIN_FILE_BYTES`] or
    /// [`MIN_FILE_AGE`], or a total under one file's limit.
    pub fn validate(&self) -> Result<(), RotationError> {
        if let Some(b) = self.max_bytes.filter(|b| *b < MIN_FILE_BYTES) {
            return Err(too_small("file size limit", bytesize::ByteSize(b), bytesize::ByteSize(MIN_FILE_BYTES)));
        }
        if let Some(a) = self.max_age.filter(|a| *a < MIN_FILE_AGE) {
            return Err(too_small(
                "file age limit",
                humantime::format_duration(a),
                humantime::format_duration(MIN_FILE_AGE),
            ));
        }
        let least = self.max_bytes.unwrap_or(MIN_FILE_BYTES);
        if let Some(k) = self.keep_bytes.filter(|k| *k < least) {
            return Err(too_small("total to keep", bytesize::ByteSize(k), bytesize::ByteSize(least)));
        }
        Ok(())
    }

    /// Whether a file of `bytes` open for `age` is to be closed.
    pub(crate) fn due(&self, bytes: u64, age: Duration) -> bool {
        self.max_bytes.is_some_and(|m| bytes >= m) || self.max_age.is_some_and(|m| age >= m)
    }
}

fn too_small(what: &'static str, value: impl std::fmt::Display, least: impl std::fmt::Display) -> RotationError {
    RotationError::TooSmall { what, value: value.to_string(), least: least.to_string() }
}

/// A size as people write it (`512MB` = 512 000 000 bytes, `2GiB`, `20 GB`).
pub fn parse_size(text: &str) -> Result<u64, RotationError> {
    text.trim().parse::<bytesize::ByteSize>().map(|b| b.0).map_err(|_| RotationError::Unreadable(text.to_string()))
}

/// `--trace-rotate`: a size, a duration, or both separated by a comma (`512MB`, `1h`,
/// `512MB,1h`); the file is closed at whichever comes first.
pub fn parse_rotate(text: &str) -> Result<(Option<u64>, Option<Duration>), RotationError> {
    let (mut bytes, mut age) = (None, None);
    for part in text.split(',').map(str::trim) {
        if let Ok(d) = humantime::parse_duration(part) {
            age = Some(d);
        } else {
            bytes = Some(parse_size(part)?);
        }
    }
    Ok((bytes, age))
}

/// The lock file that keeps a second writer out of a directory.
const LOCK: &str = ".cldnav-trace.lock";

/// Why a trace directory cannot be taken.
#[derive(Debug, thiserror::Error)]
pub enum DirLockError {
    /// Another writer (a daemon still running) holds it.
    #[error(
        "another cldnav writes into {0} (one writer per trace directory: its retention would remove the other's files)"
    )]
    Held(PathBuf),
    /// The lock file could not be opened.
    #[error("cannot open {path}")]
    Open {
        /// The lock file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// An exclusive `flock` on the directory's lock file, held while the writer runs and released by
/// the kernel when the process ends, however it ends.
#[derive(Debug)]
pub struct DirLock {
    /// Held open: the lock lives as long as the descriptor.
    _file: std::fs::File,
}

impl DirLock {
    /// Takes `dir`'s lock, or says who has it.
    pub fn take(dir: &Path) -> Result<Self, DirLockError> {
        use std::os::unix::fs::OpenOptionsExt;
        use std::os::unix::io::AsRawFd;
        let path = dir.join(LOCK);
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .mode(0o600)
            .custom_flags(libc::O_NOFOLLOW)
            .open(&path)
            .map_err(|source| DirLockError::Open { path: path.clone(), source })?;
        // SAFETY: flock on a descriptor this function owns; no memory is involved.
        let taken = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0;
        if taken {
            Ok(Self { _file: file })
        } else {
            Err(DirLockError::Held(dir.to_path_buf()))
        }
    }
}

const PREFIX: &str = "cldnav-";
const SUFFIX: &str = ".mcap";

/// The name of a file begun at `at`, with `attempt` > 0 to make it unique.
fn file_name(at: SystemTime, attempt: u32) -> String {
    let since = at.duration_since(SystemTime::UNIX_EPOCH).unwrap_or_default();
    let t = chrono::DateTime::from_timestamp(since.as_secs() as i64, since.subsec_nanos()).unwrap_or_default();
    let stamp = t.format("%Y%m%dT%H%M%S%.3fZ");
    if attempt == 0 {
        format!("{PREFIX}{stamp}{SUFFIX}")
    } else {
        format!("{PREFIX}{stamp}-{attempt}{SUFFIX}")
    }
}

/// Whether `name` is one of our file names.
fn is_trace_name(name: &str) -> bool {
    name.strip_prefix(PREFIX).and_then(|r| r.strip_suffix(SUFFIX)).is_some_and(|stamp| {
        stamp.len() >= 20
            && stamp.as_bytes().get(8) == Some(&b'T')
            && stamp.chars().all(|c| c.is_ascii_alphanumeric() || c == '.' || c == '-')
    })
}

/// A path in `dir` for a file begun now that no file has.
pub(crate) fn next_path(dir: &Path) -> PathBuf {
    let now = SystemTime::now();
    let mut attempt = 0;
    loop {
        let p = dir.join(file_name(now, attempt));
        if attempt >= 1000 || std::fs::symlink_metadata(&p).is_err() {
            return p;
        }
        attempt += 1;
    }
}

/// The trace files of `dir` in time order, with their sizes.
pub fn trace_files(dir: &Path) -> std::io::Result<Vec<(PathBuf, u64)>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name();
        let Some(name) = name.to_str().filter(|n| is_trace_name(n)) else { continue };
        // Followed: a link to a trace file is read; a dangling one, a loop or a FIFO is not a file.
        let path = dir.join(name);
        if let Some(meta) = std::fs::metadata(&path).ok().filter(|m| m.is_file()) {
            files.push((path, meta.len()));
        }
    }
    files.sort();
    Ok(files)
}

/// Removes the oldest trace files of `dir` while they total more than `keep` bytes, never
/// `current`; returns how many it removed.
pub(crate) fn sweep(dir: &Path, keep: u64, current: &Path) -> std::io::Result<u64> {
    let files = trace_files(dir)?;
    let mut total: u64 = files.iter().map(|(_, b)| b).sum();
    let mut removed = 0;
    for (path, bytes) in &files {
        if total <= keep {
            break;
        }
        if path == current {
            continue;
        }
        std::fs::remove_file(path)?;
        total -= bytes;
        removed += 1;
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_sort_as_their_times_and_only_ours_are_read() {
        let a = file_name(SystemTime::UNIX_EPOCH + Duration::from_millis(1_766_345_103_123), 0);
        assert_eq!(a, "cldnav-20251221T192503.123Z.mcap");
        let b = file_name(SystemTime::UNIX_EPOCH + Duration::from_millis(1_766_345_103_124), 0);
        assert!(a < b);
        assert!(is_trace_name(&a) && is_trace_name(&file_name(SystemTime::now(), 3)));
        for other in ["trace.mcap", "cldnav-notes.mcap", "cldnav-20251221T192503.123Z.mcap.tmp", ".cldnav-x.mcap"] {
            assert!(!is_trace_name(other), "{other}");
        }
    }

    #[test]
    fn sizes_and_durations_read_as_written() {
        assert_eq!(parse_size("512MB"), Ok(512_000_000));
        assert_eq!(parse_size("2GiB"), Ok(2 << 30));
        assert_eq!(parse_rotate("512MB,1h"), Ok((Some(512_000_000), Some(Duration::from_secs(3600)))));
        assert_eq!(parse_rotate("30min"), Ok((None, Some(Duration::from_secs(1800)))));
        assert!(matches!(parse_rotate("soon"), Err(RotationError::Unreadable(_))));
        let tiny = Rotation { max_bytes: Some(1000), ..Rotation::default() };
        assert_eq!(parse_size("64KiB"), Ok(MIN_FILE_BYTES));
        assert!(matches!(tiny.validate(), Err(RotationError::TooSmall { what: "file size limit", .. })));
        let keep = Rotation { max_bytes: Some(512_000_000), keep_bytes: Some(100_000_000), ..Rotation::default() };
        assert!(keep.validate().is_err(), "keeping less than one file is refused");
        assert!(Rotation { max_age: Some(Duration::from_secs(3600)), ..Rotation::default() }.validate().is_ok());
    }

    #[test]
    fn the_sweep_removes_the_oldest_and_never_the_current_file() {
        let dir = std::env::temp_dir().join(format!("cldnav-sweep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let names: Vec<PathBuf> = (0..4)
            .map(|i| dir.join(file_name(SystemTime::UNIX_EPOCH + Duration::from_secs(1_700_000_000 + i), 0)))
            .collect();
        for n in &names {
            std::fs::write(n, vec![0u8; 100]).unwrap();
        }
        std::fs::write(dir.join("keep-me.txt"), vec![0u8; 1000]).unwrap();
        assert_eq!(sweep(&dir, 250, &names[3]).unwrap(), 2);
        let left: Vec<PathBuf> = trace_files(&dir).unwrap().into_iter().map(|(p, _)| p).collect();
        assert_eq!(left, names[2..].to_vec());
        assert_eq!(sweep(&dir, 0, &names[3]).unwrap(), 1, "the current file stays");
        assert!(names[3].exists() && dir.join("keep-me.txt").exists());
        let held = DirLock::take(&dir).unwrap();
        assert!(matches!(DirLock::take(&dir), Err(DirLockError::Held(_))), "one writer per directory");
        drop(held);
        assert!(DirLock::take(&dir).is_ok(), "released with its writer");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
