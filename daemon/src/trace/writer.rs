//! The trace writer: its own thread, behind a bounded queue that it polls every `POLL_EVERY`
//! (the solve thread never wakes it). The solve thread never waits on
//! disk: a solve record that finds the queue full is dropped and counted. Configuration records
//! go through a separate unbounded queue, because replay needs every one (they are rare).
//!
//! The file is chunked and LZ4-compressed; the writer closes a chunk at least every
//! `FLUSH_EVERY + POLL_EVERY` so that a process killed with SIGKILL loses at most that much, and writes the
//! index and summary at clean shutdown ([`TraceWriter::finish`]).
//!
//! The file is created owner-only ([`DEFAULT_MODE`], 0600): a trace holds the site's map (every
//! obstacle), the sensors' positions and powers and the robot's whole path, which is the
//! site's business, not every local user's. The mode is set explicitly after opening (not left to
//! the umask, and also on a file that existed), and is a setting ([`TraceOptions::mode`],
//! `--trace-mode` on `cldnav daemon`, `sim` and `demo`) for a site that wants a group to read it.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TryRecvError, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::foxglove::{scene_update, scene_update_schema};
use super::record::{ConfigRecord, SolveRecord, TraceStats, TOPIC_CONFIG, TOPIC_SCENE, TOPIC_SOLVE, TOPIC_STATS};
use super::schema;
use crate::planner::mission::Mission;

/// Longest time between two chunk flushes.
pub(crate) const FLUSH_EVERY: Duration = Duration::from_secs(1);
/// Default capacity of the solve queue.
pub const QUEUE: usize = 256;
/// Default permissions of a trace file: read and write for its owner only.
pub const DEFAULT_MODE: u32 = 0o600;

/// How a trace file is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraceOptions {
    /// Capacity of the solve queue.
    pub queue: usize,
    /// Unix permission bits of the file (at most 0o777).
    pub mode: u32,
}

impl Default for TraceOptions {
    fn default() -> Self {
        Self { queue: QUEUE, mode: DEFAULT_MODE }
    }
}

/// Parses permission bits written in octal (`600`, `0640`, `0o640`), at most `777`.
pub fn parse_mode(text: &str) -> Result<u32, String> {
    let t = text.trim();
    let digits = t.strip_prefix("0o").unwrap_or(t);
    match u32::from_str_radix(digits, 8) {
        Ok(m) if m <= 0o777 && !digits.is_empty() => Ok(m),
        _ => Err(format!("\"{text}\" is not a file mode (octal permission bits, at most 777, e.g. 600 or 640)")),
    }
}
/// How often the writer thread looks at its queues. It polls rather than blocks: a blocked
/// thread has to be woken by the solve thread, which cost the daemon ~20 us per record on these
/// machines (an inter-processor interrupt), right when the robot's next state may be arriving.
/// At 20 ms the queue holds 256 records of slack for up to 12 800 solves per second.
pub(crate) const POLL_EVERY: Duration = Duration::from_millis(20);

/// Why the trace could not be written.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The file could not be created.
    #[error("cannot create trace {path}")]
    Create {
        /// The path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file mode beyond the permission bits.
    #[error("trace file mode {0:#o} is not permission bits (at most 0o777)")]
    Mode(u32),
    /// The MCAP writer failed (disk full, ...).
    #[error("writing the trace failed: {0}")]
    Mcap(String),
    /// The writer thread panicked.
    #[error("the trace writer thread stopped unexpectedly")]
    Thread,
}

/// A handle to the writer thread.
pub struct TraceWriter {
    solves: Option<SyncSender<Box<SolveRecord>>>,
    configs: Option<Sender<Box<ConfigRecord>>>,
    dropped: Arc<AtomicU64>,
    handle: Option<JoinHandle<Result<TraceStats, TraceError>>>,
}

fn mcap_err(e: impl std::fmt::Display) -> TraceError {
    TraceError::Mcap(e.to_string())
}

struct Channels {
    config: u16,
    solve: u16,
    scene: u16,
    stats: u16,
}

/// Creates a new file with exactly `mode` as its permissions and moves it to `path`.
///
/// Whatever stood at `path` is never opened: the file is created new (`O_EXCL`, not following a
/// symbolic link) beside it under a temporary name, then renamed over `path`, which replaces a
/// symbolic link or an earlier trace as a directory entry and leaves what it pointed to, or any
/// other hard link of it, untouched. A daemon running as root with its trace in a shared
/// directory can therefore not be made to truncate another file.
fn create_file(path: &Path, mode: u32) -> Result<std::fs::File, TraceError> {
    use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
    let err = |source| TraceError::Create { path: path.to_path_buf(), source };
    let name = path.file_name().ok_or_else(|| err(std::io::Error::other("the path names no file")))?;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut attempt = 0u32;
    let (temp, file) = loop {
        let temp = dir.join(format!(".{}.{}-{attempt}.tmp", name.to_string_lossy(), std::process::id()));
        // Created with the mode, so it is never readable by others, not even for a moment.
        let opened = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(mode)
            .custom_flags(libc::O_NOFOLLOW)
            .open(&temp);
        match opened {
            Ok(file) => break (temp, file),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt < 16 => attempt += 1,
            Err(e) => return Err(err(e)),
        }
    };
    // Set exactly: the umask may have removed bits.
    let placed =
        file.set_permissions(std::fs::Permissions::from_mode(mode)).and_then(|()| std::fs::rename(&temp, path));
    if let Err(e) = placed {
        let _ = std::fs::remove_file(&temp);
        return Err(err(e));
    }
    Ok(file)
}

fn open(file: std::fs::File) -> Result<(mcap::Writer<BufWriter<std::fs::File>>, Channels), TraceError> {
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Lz4))
        .chunk_size(Some(256 * 1024))
        .profile("")
        .library(concat!("cldnav ", env!("CARGO_PKG_VERSION")))
        .create(BufWriter::new(file))
        .map_err(mcap_err)?;
    let none = BTreeMap::new();
    let channel = |w: &mut mcap::Writer<_>, schema: &str, data: &[u8], topic: &str| -> Result<u16, TraceError> {
        let id = w.add_schema(schema, "jsonschema", data).map_err(mcap_err)?;
        w.add_channel(id, topic, "json", &none).map_err(mcap_err)
    };
    let channels = Channels {
        config: channel(&mut w, "cldnav.Config", &schema::config().map_err(mcap_err)?, TOPIC_CONFIG)?,
        solve: channel(&mut w, "cldnav.Solve", &schema::solve().map_err(mcap_err)?, TOPIC_SOLVE)?,
        scene: channel(
            &mut w,
            "foxglove.SceneUpdate",
            &serde_json::to_vec(&scene_update_schema()).map_err(mcap_err)?,
            TOPIC_SCENE,
        )?,
        stats: channel(&mut w, "cldnav.TraceStats", &schema::stats().map_err(mcap_err)?, TOPIC_STATS)?,
    };
    Ok((w, channels))
}

fn write_json<W: std::io::Write + std::io::Seek>(
    w: &mut mcap::Writer<W>,
    channel: u16,
    sequence: u32,
    time_ns: u64,
    value: &impl serde::Serialize,
) -> Result<u64, TraceError> {
    let data = serde_json::to_vec(value).map_err(mcap_err)?;
    let header =
        mcap::records::MessageHeader { channel_id: channel, sequence, log_time: time_ns, publish_time: time_ns };
    w.write_to_known_channel(&header, &data).map_err(mcap_err)?;
    Ok(data.len() as u64)
}

fn run_thread(
    file: std::fs::File,
    solves: Receiver<Box<SolveRecord>>,
    configs: Receiver<Box<ConfigRecord>>,
    dropped: Arc<AtomicU64>,
) -> Result<TraceStats, TraceError> {
    let (mut w, ch) = open(file)?;
    let mut stats = TraceStats::default();
    let mut missions: BTreeMap<u64, Mission> = BTreeMap::new();
    let mut last_flush = Instant::now();
    let mut last_time = 0u64;
    let drain_configs = |w: &mut mcap::Writer<_>,
                         stats: &mut TraceStats,
                         missions: &mut BTreeMap<u64, Mission>,
                         t: u64|
     -> Result<(), TraceError> {
        while let Ok(rec) = configs.try_recv() {
            write_json(w, ch.config, stats.configs_written as u32, t, &rec)?;
            stats.configs_written += 1;
            missions.insert(rec.version, rec.mission);
        }
        Ok(())
    };
    loop {
        let mut disconnected = false;
        loop {
            match solves.try_recv() {
                Ok(rec) => {
                    last_time = rec.stamp_ns;
                    drain_configs(&mut w, &mut stats, &mut missions, last_time)?;
                    write_json(&mut w, ch.solve, stats.solves_written as u32, rec.stamp_ns, &rec)?;
                    if let Some(mission) = missions.get(&rec.config_version).or_else(|| missions.values().next_back()) {
                        write_json(
                            &mut w,
                            ch.scene,
                            stats.solves_written as u32,
                            rec.stamp_ns,
                            &scene_update(&rec, mission),
                        )?;
                    }
                    stats.solves_written += 1;
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    disconnected = true;
                    break;
                }
            }
        }
        drain_configs(&mut w, &mut stats, &mut missions, last_time)?;
        if last_flush.elapsed() >= FLUSH_EVERY {
            w.flush().map_err(mcap_err)?;
            last_flush = Instant::now();
        }
        if disconnected {
            break;
        }
        std::thread::sleep(POLL_EVERY);
    }
    drain_configs(&mut w, &mut stats, &mut missions, last_time)?;
    stats.solves_dropped = dropped.load(Ordering::Relaxed);
    write_json(&mut w, ch.stats, 0, last_time, &stats)?;
    w.finish().map_err(mcap_err)?;
    let file = w.into_inner().into_inner().map_err(|e| mcap_err(e.error()))?;
    stats.bytes = file.metadata().map_or(0, |m| m.len());
    Ok(stats)
}

impl TraceWriter {
    /// Creates the file (mode [`DEFAULT_MODE`]) and starts the writer thread, with a solve queue
    /// of `capacity`.
    pub fn create(path: &Path, capacity: usize) -> Result<Self, TraceError> {
        Self::create_with(path, &TraceOptions { queue: capacity, ..TraceOptions::default() })
    }

    /// Creates the file with `options.mode` and starts the writer thread with a solve queue of
    /// `options.queue`.
    pub fn create_with(path: &Path, options: &TraceOptions) -> Result<Self, TraceError> {
        let mode = options.mode;
        if mode > 0o777 {
            return Err(TraceError::Mode(mode));
        }
        // Fail here, not in the thread, when the file cannot be created.
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| TraceError::Create { path: path.to_path_buf(), source })?;
        }
        let file = create_file(path, mode)?;
        let (solve_tx, solve_rx) = mpsc::sync_channel(options.queue.max(1));
        let (config_tx, config_rx) = mpsc::channel();
        let dropped = Arc::new(AtomicU64::new(0));
        let d = dropped.clone();
        let handle = std::thread::Builder::new()
            .name("cldnav-trace".into())
            .spawn(move || run_thread(file, solve_rx, config_rx, d))
            .map_err(|e| TraceError::Mcap(format!("cannot start the writer thread: {e}")))?;
        Ok(Self { solves: Some(solve_tx), configs: Some(config_tx), dropped, handle: Some(handle) })
    }

    /// Queues a configuration record (never dropped).
    pub fn config(&self, rec: ConfigRecord) {
        if let Some(tx) = &self.configs {
            let _ = tx.send(Box::new(rec));
        }
    }

    /// Queues a solve record without waiting; returns false (and counts it) if the queue was full
    /// or the writer has stopped.
    pub fn solve(&self, rec: SolveRecord) -> bool {
        let Some(tx) = &self.solves else { return false };
        match tx.try_send(Box::new(rec)) {
            Ok(()) => true,
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Solve records dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Stops the thread after it has written everything queued, writes the summary and index,
    /// and returns the counts.
    pub fn finish(mut self) -> Result<TraceStats, TraceError> {
        self.solves.take();
        self.configs.take();
        match self.handle.take().map(|h| h.join()) {
            Some(Ok(r)) => r,
            _ => Err(TraceError::Thread),
        }
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        self.solves.take();
        self.configs.take();
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("cldnav-writer-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A symbolic link planted at the trace path is replaced, not followed: its target keeps
    /// its bytes and its permissions.
    #[test]
    fn a_symbolic_link_at_the_trace_path_leaves_its_target_untouched() {
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("link");
        let target = dir.join("precious");
        std::fs::write(&target, b"not a trace").unwrap();
        std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o644)).unwrap();
        let path = dir.join("run.mcap");
        std::os::unix::fs::symlink(&target, &path).unwrap();
        let writer = TraceWriter::create_with(&path, &TraceOptions::default()).unwrap();
        writer.finish().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"not a trace");
        assert_eq!(std::fs::metadata(&target).unwrap().permissions().mode() & 0o777, 0o644);
        let meta = std::fs::symlink_metadata(&path).unwrap();
        assert!(meta.file_type().is_file(), "the link was replaced by the trace");
        assert_eq!(meta.permissions().mode() & 0o777, 0o600);
        assert!(std::fs::read(&path).unwrap().starts_with(b"\x89MCAP"), "an MCAP file");
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(leftovers.is_empty(), "no temporary file left: {leftovers:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A hard link to another file at the trace path is not truncated through.
    #[test]
    fn a_hard_link_at_the_trace_path_is_not_written_through() {
        let dir = scratch("hard");
        let other = dir.join("other");
        std::fs::write(&other, b"keep me").unwrap();
        let path = dir.join("run.mcap");
        std::fs::hard_link(&other, &path).unwrap();
        TraceWriter::create_with(&path, &TraceOptions::default()).unwrap().finish().unwrap();
        assert_eq!(std::fs::read(&other).unwrap(), b"keep me");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A directory at the trace path is refused with the path named, and left as it was.
    #[test]
    fn a_directory_at_the_trace_path_is_refused() {
        let dir = scratch("dir");
        let path = dir.join("run.mcap");
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("inside"), b"x").unwrap();
        match TraceWriter::create_with(&path, &TraceOptions::default()) {
            Err(TraceError::Create { path: p, .. }) => assert_eq!(p, path),
            other => panic!("must be refused: {:?}", other.err()),
        }
        assert_eq!(std::fs::read(path.join("inside")).unwrap(), b"x");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
