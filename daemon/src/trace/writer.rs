//! The trace writer: its own thread, behind a bounded queue that it polls every `POLL_EVERY`
//! (the solve thread never wakes it). The solve thread never waits on
//! disk: a solve record that finds the queue full is dropped and counted. Configuration records
//! go through a separate unbounded queue, because replay needs every one (they are rare).
//!
//! The file is chunked and zstd-compressed (level 3 by default, no compression threads of its
//! own); the writer closes a chunk at least every `FLUSH_EVERY + POLL_EVERY` so that a process
//! killed with SIGKILL loses at most that much, and writes the index and summary at clean
//! shutdown ([`TraceWriter::finish`]). What each record keeps is the [`RecordPolicy`]'s; a
//! directory of rotated files is [`TraceWriter::create_in`]'s (`trace_dir.rs`).
//!
//! The file is created owner-only ([`DEFAULT_MODE`], 0600): a trace holds the site's map (every
//! obstacle), the sensors' positions and powers and the robot's whole path, which is the
//! site's business, not every local user's. The mode is set explicitly after opening (not left to
//! the umask, and also on a file that existed), and is a setting ([`TraceOptions::mode`],
//! `--trace-mode` on `cldnav daemon`, `sim` and `demo`) for a site that wants a group to read it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TryRecvError, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::live_view::{LiveStats, LiveView, LiveViewError};
use super::mcap_file::McapFile;
use super::record::{ConfigRecord, SolveRecord, TraceStats};
use super::record_policy::{RecordPolicy, RecordPolicyError, Recorder};
use super::trace_dir::{self, Rotation, RotationError};
use crate::planner::mission::Mission;

/// Longest time between two chunk flushes.
pub(crate) const FLUSH_EVERY: Duration = Duration::from_secs(1);
/// Default capacity of the solve queue.
pub const QUEUE: usize = 256;
/// Default permissions of a trace file: read and write for its owner only.
pub const DEFAULT_MODE: u32 = 0o600;

/// How a trace file's chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TraceCompression {
    /// zstd at this level (1 to 19; 3 is zstd's own default).
    Zstd {
        /// The level.
        level: u32,
    },
    /// LZ4 (what traces were before zstd; faster, about twice the bytes).
    Lz4,
    /// None.
    None,
}

impl Default for TraceCompression {
    fn default() -> Self {
        TraceCompression::Zstd { level: 3 }
    }
}

impl std::str::FromStr for TraceCompression {
    type Err = String;

    /// `zstd` (level 3), `zstd-N`, `lz4` or `none`.
    fn from_str(text: &str) -> Result<Self, String> {
        let bad = || format!("\"{text}\" is not a compression (zstd, zstd-1 ... zstd-19, lz4, none)");
        match text.trim() {
            "zstd" => Ok(Self::default()),
            "lz4" => Ok(Self::Lz4),
            "none" => Ok(Self::None),
            t => match t.strip_prefix("zstd-").map(str::parse::<u32>) {
                Some(Ok(level)) if (1..=19).contains(&level) => Ok(Self::Zstd { level }),
                _ => Err(bad()),
            },
        }
    }
}

/// How a trace is written.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceOptions {
    /// Capacity of the solve queue.
    pub queue: usize,
    /// Unix permission bits of the file (at most 0o777).
    pub mode: u32,
    /// How chunks are compressed.
    pub compression: TraceCompression,
    /// What each record keeps beyond its inputs and brief, and how often the scene is written.
    pub policy: RecordPolicy,
    /// The robot the trace is of (the daemon's service prefix), written into every file as the
    /// MCAP metadata record `cldnav` (`robot`), for a fleet's tables.
    pub robot: Option<String>,
    /// Serve the scene, solve and configuration messages to Foxglove on this address while
    /// writing them (`live_view.rs`).
    pub live: Option<std::net::SocketAddr>,
}

impl Default for TraceOptions {
    fn default() -> Self {
        Self {
            queue: QUEUE,
            mode: DEFAULT_MODE,
            compression: TraceCompression::default(),
            policy: RecordPolicy::default(),
            robot: None,
            live: None,
        }
    }
}

impl TraceOptions {
    /// Refuses a file mode beyond the permission bits, a zstd level outside 1 to 19 and a
    /// policy [`RecordPolicy::validate`] refuses.
    pub fn validate(&self) -> Result<(), TraceError> {
        if self.mode > 0o777 {
            return Err(TraceError::Mode(self.mode));
        }
        if let TraceCompression::Zstd { level } = self.compression {
            if !(1..=19).contains(&level) {
                return Err(TraceError::Level(level));
            }
        }
        self.policy.validate().map_err(TraceError::Policy)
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
    /// The file (or the directory) could not be created.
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
    /// A zstd level outside 1 to 19.
    #[error("zstd level {0} is outside 1 to 19")]
    Level(u32),
    /// A record policy refused.
    #[error("invalid trace record policy")]
    Policy(#[source] RecordPolicyError),
    /// A rotation refused.
    #[error("invalid trace rotation")]
    Rotation(#[source] RotationError),
    /// The live view could not start.
    #[error("cannot start the live view")]
    Live(#[source] LiveViewError),
    /// Another writer holds the trace directory.
    #[error("cannot write the trace directory")]
    Dir(#[source] trace_dir::DirLockError),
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
    live: Option<(Arc<LiveStats>, u16)>,
}

/// Where the writer thread writes.
enum Destination {
    /// One file, for as long as the writer runs.
    File,
    /// A directory of files begun by start time, held by this writer alone.
    Dir { dir: PathBuf, rotation: Rotation, _lock: trace_dir::DirLock },
}

/// The writer thread's state.
struct Thread {
    destination: Destination,
    options: TraceOptions,
    file: McapFile,
    recorder: Recorder,
    /// Missions by version, from the oldest a record may still name.
    missions: BTreeMap<u64, Mission>,
    totals: Totals,
    live: Option<LiveView>,
}

/// The counts of the files already closed.
struct Totals {
    dropped: Arc<AtomicU64>,
    /// Drops counted when the open file was begun.
    dropped_before: u64,
    closed: TraceStats,
}

impl Totals {
    /// Finishes `file`, adding its counts.
    fn close(&mut self, file: McapFile) -> Result<(), TraceError> {
        let now = self.dropped.load(Ordering::Relaxed);
        let s = file.finish(now - self.dropped_before)?;
        self.dropped_before = now;
        let c = &mut self.closed;
        c.solves_written += s.solves_written;
        c.solves_dropped += s.solves_dropped;
        c.configs_written += s.configs_written;
        c.plans_kept += s.plans_kept;
        c.scenes_written += s.scenes_written;
        c.bytes += s.bytes;
        c.files += 1;
        Ok(())
    }
}

impl Thread {
    fn config(&mut self, rec: ConfigRecord) -> Result<(), TraceError> {
        let data = self.file.config(&rec)?;
        if let Some(l) = &self.live {
            l.config(&data);
        }
        self.missions.insert(rec.version, rec.mission);
        Ok(())
    }

    fn solve(&mut self, mut rec: SolveRecord) -> Result<(), TraceError> {
        // Versions only grow: older missions are named by no record to come.
        self.missions = self.missions.split_off(&rec.config_version);
        self.file.ensure_config(rec.config_version, &self.missions)?;
        let keep = self.recorder.keep(&rec);
        let mission = self.missions.get(&rec.config_version).or_else(|| self.missions.values().next_back());
        if let (true, Some(outcome), Some(mission)) = (keep.scene, rec.outcome.as_ref(), mission) {
            let data = self.file.scene(&rec, &outcome.plan, mission)?;
            if let Some(l) = &self.live {
                l.scene(&data);
            }
        }
        let controls = rec.outcome.as_ref().map(|o| o.plan.controls.clone()).unwrap_or_default();
        if !keep.outcome {
            rec.outcome = None;
        }
        let data = self.file.solve(rec, controls)?;
        if let Some(l) = &self.live {
            l.solve(&data);
        }
        Ok(())
    }

    /// Closes the open chunk, and the file too when its limits say so.
    fn flush(&mut self) -> Result<(), TraceError> {
        self.file.flush()?;
        self.rotate_if_due()
    }

    /// Closes the file and begins the next when it has reached its size or age limit (its size
    /// grows chunk by chunk, as the MCAP writer closes them).
    fn rotate_if_due(&mut self) -> Result<(), TraceError> {
        let Destination::Dir { dir, rotation, .. } = &self.destination else { return Ok(()) };
        if !rotation.due(self.file.bytes(), self.file.opened.elapsed()) {
            return Ok(());
        }
        let next = McapFile::create(&trace_dir::next_path(dir), &self.options)?;
        let done = std::mem::replace(&mut self.file, next);
        self.totals.close(done)?;
        if let Some(keep) = rotation.keep_bytes {
            // Room for the file just begun to grow to its own limit.
            match trace_dir::sweep(dir, keep.saturating_sub(rotation.max_bytes.unwrap_or(0)), &self.file.path) {
                Ok(n) => self.totals.closed.files_removed += n,
                Err(e) => tracing::warn!(dir = %dir.display(), error = %e, "trace retention: cannot remove old files"),
            }
        }
        tracing::info!(file = %self.file.path.display(), "trace file begun");
        Ok(())
    }

    fn run(
        mut self,
        solves: Receiver<Box<SolveRecord>>,
        configs: Receiver<Box<ConfigRecord>>,
    ) -> Result<TraceStats, TraceError> {
        let mut last_flush = Instant::now();
        loop {
            let mut disconnected = false;
            loop {
                match solves.try_recv() {
                    Ok(rec) => {
                        while let Ok(c) = configs.try_recv() {
                            self.config(*c)?;
                        }
                        self.solve(*rec)?;
                        self.rotate_if_due()?;
                    }
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => {
                        disconnected = true;
                        break;
                    }
                }
            }
            while let Ok(c) = configs.try_recv() {
                self.config(*c)?;
            }
            if disconnected {
                break;
            }
            if last_flush.elapsed() >= FLUSH_EVERY {
                self.flush()?;
                last_flush = Instant::now();
            }
            std::thread::sleep(POLL_EVERY);
        }
        let Thread { file, mut totals, .. } = self;
        totals.close(file)?;
        Ok(totals.closed)
    }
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
        options.validate()?;
        // The live view first: a port in use must not have replaced the file at `path`.
        let live = options.live.map(LiveView::start).transpose().map_err(TraceError::Live)?;
        // Fail here, not in the thread, when the file cannot be created.
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| TraceError::Create { path: path.to_path_buf(), source })?;
        }
        let file = McapFile::create(path, options)?;
        Self::start(Destination::File, file, options, live)
    }

    /// Writes into the directory `dir` (created if missing): a file per start time, closed and
    /// begun anew at `rotation`'s limits, the oldest removed beyond its total.
    pub fn create_in(dir: &Path, options: &TraceOptions, rotation: &Rotation) -> Result<Self, TraceError> {
        options.validate()?;
        rotation.validate().map_err(TraceError::Rotation)?;
        std::fs::create_dir_all(dir).map_err(|source| TraceError::Create { path: dir.to_path_buf(), source })?;
        let lock = trace_dir::DirLock::take(dir).map_err(TraceError::Dir)?;
        let live = options.live.map(LiveView::start).transpose().map_err(TraceError::Live)?;
        let file = McapFile::create(&trace_dir::next_path(dir), options)?;
        let destination = Destination::Dir { dir: dir.to_path_buf(), rotation: *rotation, _lock: lock };
        Self::start(destination, file, options, live)
    }

    fn start(
        destination: Destination,
        file: McapFile,
        options: &TraceOptions,
        live: Option<LiveView>,
    ) -> Result<Self, TraceError> {
        let live_stats = live.as_ref().map(|l| (l.stats.clone(), l.port()));
        let (solve_tx, solve_rx) = mpsc::sync_channel(options.queue.max(1));
        let (config_tx, config_rx) = mpsc::channel();
        let dropped = Arc::new(AtomicU64::new(0));
        let thread = Thread {
            destination,
            options: options.clone(),
            file,
            recorder: Recorder::new(options.policy),
            missions: BTreeMap::new(),
            totals: Totals { dropped: dropped.clone(), dropped_before: 0, closed: TraceStats::default() },
            live,
        };
        let handle = std::thread::Builder::new()
            .name("cldnav-trace".into())
            .spawn(move || thread.run(solve_rx, config_rx))
            .map_err(|e| TraceError::Mcap(format!("cannot start the writer thread: {e}")))?;
        Ok(Self { solves: Some(solve_tx), configs: Some(config_tx), dropped, handle: Some(handle), live: live_stats })
    }

    /// The live view's counts and port, when it runs.
    pub fn live(&self) -> Option<(&LiveStats, u16)> {
        self.live.as_ref().map(|(s, p)| (s.as_ref(), *p))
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
    /// and returns the counts (summed over the files, for a directory).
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
