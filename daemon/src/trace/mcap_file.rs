//! One open trace file: created safely, its schemas and channels written, records appended,
//! and closed with its statistics, index and summary.

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::foxglove::{scene_update, scene_update_schema};
use super::record::{ConfigRecord, SolveRecord, TraceStats, TOPIC_CONFIG, TOPIC_SCENE, TOPIC_SOLVE, TOPIC_STATS};
use super::schema;
use super::writer::{TraceCompression, TraceError, TraceOptions};

/// Name of the MCAP metadata record that says which robot a file is of.
pub(crate) const METADATA: &str = "cldnav";
use crate::model::kinematics::Control;
use crate::planner::mission::Mission;
use crate::planner::Plan;

fn mcap_err(e: impl std::fmt::Display) -> TraceError {
    TraceError::Mcap(e.to_string())
}

struct Channels {
    config: u16,
    solve: u16,
    scene: u16,
    stats: u16,
}

/// An open trace file.
pub(crate) struct McapFile {
    w: mcap::Writer<BufWriter<std::fs::File>>,
    /// The same file, to ask its size.
    probe: std::fs::File,
    ch: Channels,
    pub(crate) path: PathBuf,
    pub(crate) opened: Instant,
    /// Configuration versions written into this file.
    configs: BTreeSet<u64>,
    pub(crate) stats: TraceStats,
    last_time: u64,
    /// The last solve record's plan sequence and controls.
    last_plan: Option<(u64, Vec<Control>)>,
}

/// Creates a new file with exactly `mode` as its permissions and moves it to `path`.
///
/// Whatever stood at `path` is never opened: the file is created new (`O_EXCL`, not following a
/// symbolic link) beside it under a temporary name, then renamed over `path`, which replaces a
/// symbolic link or an earlier trace as a directory entry and leaves what it pointed to, or any
/// other hard link of it, untouched. A daemon running as root with its trace in a shared
/// directory can therefore not be made to truncate another file.
pub(crate) fn create_file(path: &Path, mode: u32) -> Result<std::fs::File, TraceError> {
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

impl McapFile {
    /// Creates `path` (see [`create_file`]) and writes the header, the robot's metadata, the
    /// schemas and the channels.
    pub(crate) fn create(path: &Path, options: &TraceOptions) -> Result<Self, TraceError> {
        let file = create_file(path, options.mode)?;
        let probe = file.try_clone().map_err(|source| TraceError::Create { path: path.to_path_buf(), source })?;
        let write = mcap::WriteOptions::new().chunk_size(Some(256 * 1024)).profile("");
        let write = match options.compression {
            // No compression threads of zstd's own: this thread compresses, and on a two-core
            // robot a pool would compete with the solver.
            TraceCompression::Zstd { level } => {
                write.compression(Some(mcap::Compression::Zstd)).compression_level(level).compression_threads(0)
            }
            TraceCompression::Lz4 => write.compression(Some(mcap::Compression::Lz4)),
            TraceCompression::None => write.compression(None),
        };
        let mut w = write
            .library(concat!("cldnav ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(mcap_err)?;
        if let Some(robot) = &options.robot {
            let metadata = BTreeMap::from([("robot".to_string(), robot.clone())]);
            w.write_metadata(&mcap::records::Metadata { name: METADATA.into(), metadata }).map_err(mcap_err)?;
        }
        let none = BTreeMap::new();
        let channel = |w: &mut mcap::Writer<_>, schema: &str, data: &[u8], topic: &str| -> Result<u16, TraceError> {
            let id = w.add_schema(schema, "jsonschema", data).map_err(mcap_err)?;
            w.add_channel(id, topic, "json", &none).map_err(mcap_err)
        };
        let ch = Channels {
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
        Ok(Self {
            w,
            probe,
            ch,
            path: path.to_path_buf(),
            opened: Instant::now(),
            configs: BTreeSet::new(),
            stats: TraceStats::default(),
            last_time: 0,
            last_plan: None,
        })
    }

    fn write_json(
        &mut self,
        channel: u16,
        sequence: u64,
        time_ns: u64,
        value: &impl serde::Serialize,
    ) -> Result<Vec<u8>, TraceError> {
        let data = serde_json::to_vec(value).map_err(mcap_err)?;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: sequence as u32,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.w.write_to_known_channel(&header, &data).map_err(mcap_err)?;
        self.last_time = self.last_time.max(time_ns);
        Ok(data)
    }

    /// Writes a configuration record (also one written into an earlier file); returns its JSON.
    pub(crate) fn config(&mut self, rec: &ConfigRecord) -> Result<Vec<u8>, TraceError> {
        let time = self.last_time;
        let data = self.write_json(self.ch.config, self.stats.configs_written, time, rec)?;
        self.stats.configs_written += 1;
        self.configs.insert(rec.version);
        Ok(data)
    }

    /// Writes the configuration `version` from `missions` unless this file has it: every record
    /// of a file finds its mission in the same file.
    pub(crate) fn ensure_config(&mut self, version: u64, missions: &BTreeMap<u64, Mission>) -> Result<(), TraceError> {
        match missions.get(&version) {
            Some(m) if !self.configs.contains(&version) => {
                self.config(&ConfigRecord { version, mission: m.clone() }).map(drop)
            }
            _ => Ok(()),
        }
    }

    /// Writes the scene of `rec`, whose plan is `plan`; returns its JSON.
    pub(crate) fn scene(&mut self, rec: &SolveRecord, plan: &Plan, mission: &Mission) -> Result<Vec<u8>, TraceError> {
        let scene = scene_update(rec, plan, mission);
        let data = self.write_json(self.ch.scene, self.stats.scenes_written, rec.stamp_ns, &scene)?;
        self.stats.scenes_written += 1;
        Ok(data)
    }

    /// Writes a solve record whose plan has `controls`; its warm start's controls are left out
    /// when they are, bit for bit, those of the record before it in this file.
    pub(crate) fn solve(&mut self, mut rec: SolveRecord, controls: Vec<Control>) -> Result<Vec<u8>, TraceError> {
        if let Some((sequence, last)) = &self.last_plan {
            let w = &rec.warm.previous_controls;
            let same = !w.is_empty()
                && w.len() == last.len()
                && w.iter().flatten().zip(last.iter().flatten()).all(|(a, b)| a.to_bits() == b.to_bits());
            if same {
                rec.warm.previous_controls = Vec::new();
                rec.warm_controls_from = Some(*sequence);
            }
        }
        self.last_plan = Some((rec.plan_sequence, controls));
        let data = self.write_json(self.ch.solve, self.stats.solves_written, rec.stamp_ns, &rec)?;
        self.stats.solves_written += 1;
        self.stats.plans_kept += u64::from(rec.outcome.is_some());
        Ok(data)
    }

    /// Closes the open chunk: everything written so far survives a crash.
    pub(crate) fn flush(&mut self) -> Result<(), TraceError> {
        self.w.flush().map_err(mcap_err)
    }

    /// The file's size on disk now (after [`Self::flush`], everything written).
    pub(crate) fn bytes(&self) -> u64 {
        self.probe.metadata().map_or(0, |m| m.len())
    }

    /// Writes the statistics record (`dropped` solve records lost while this file was open),
    /// the index and the summary; returns this file's statistics.
    pub(crate) fn finish(mut self, dropped: u64) -> Result<TraceStats, TraceError> {
        self.stats.solves_dropped = dropped;
        let stats = self.stats;
        let time = self.last_time;
        self.write_json(self.ch.stats, 0, time, &stats)?;
        self.w.finish().map_err(mcap_err)?;
        let file = self.w.into_inner().into_inner().map_err(|e| mcap_err(e.error()))?;
        Ok(TraceStats { bytes: file.metadata().map_or(0, |m| m.len()), ..stats })
    }
}
