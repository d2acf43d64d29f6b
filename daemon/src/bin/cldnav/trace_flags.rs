//! The trace flags `daemon`, `demo` and `sim` share, and the rotation flags of `daemon` and
//! `demo`.

use std::ffi::OsString;
use std::path::PathBuf;

use anyhow::{anyhow, Result};
use clap::Args;
use cldnav::trace::{RecordPolicy, Rotation, TraceCompression, TraceOptions};

/// How trace files are written.
#[derive(Args, Debug, Clone)]
pub struct TraceFlags {
    /// Permissions of the trace files, octal (they hold the site's map and sensor positions).
    #[arg(long, value_parser = cldnav::trace::writer::parse_mode, default_value = "600")]
    pub trace_mode: u32,
    /// Compression of the trace's chunks: zstd (level 3), zstd-1 ... zstd-19, lz4 or none.
    #[arg(long, default_value = "zstd")]
    pub trace_compression: TraceCompression,
    /// Keep the full plan and diagnostics of every N-th solve record (1: of every one; 0: only
    /// of those not `Ok` or cut by the deadline, which are always kept); `trace replay`
    /// regenerates the others bit for bit.
    #[arg(long, value_name = "N", default_value_t = RecordPolicy::default().plan_every)]
    pub trace_plan_every: u64,
    /// Write the Foxglove scene at most this many times a second (also with every kept plan and
    /// whenever the obstacle set changes; 0: only then).
    #[arg(long, value_name = "HZ", default_value_t = RecordPolicy::default().scene_hz)]
    pub trace_scene_hz: f64,
}

impl TraceFlags {
    /// The writer's options, with a solve queue of `queue`.
    pub fn options(&self, queue: usize) -> Result<TraceOptions> {
        let options = TraceOptions {
            queue,
            mode: self.trace_mode,
            compression: self.trace_compression,
            policy: RecordPolicy { plan_every: self.trace_plan_every, scene_hz: self.trace_scene_hz },
            robot: None,
            live: None,
        };
        options.validate()?;
        Ok(options)
    }

    /// The same flags, for a daemon this process starts.
    pub fn to_args(&self) -> Vec<OsString> {
        let compression = match self.trace_compression {
            TraceCompression::Zstd { level } => format!("zstd-{level}"),
            TraceCompression::Lz4 => "lz4".into(),
            TraceCompression::None => "none".into(),
        };
        [
            ("--trace-mode", format!("{:o}", self.trace_mode)),
            ("--trace-compression", compression),
            ("--trace-plan-every", self.trace_plan_every.to_string()),
            ("--trace-scene-hz", self.trace_scene_hz.to_string()),
        ]
        .into_iter()
        .flat_map(|(k, v)| [OsString::from(k), OsString::from(v)])
        .collect()
    }
}

/// A directory of rotated trace files.
#[derive(Args, Debug, Clone)]
pub struct TraceDirFlags {
    /// Record every solve into files in this directory, named by their start time, closed and
    /// indexed at the --trace-rotate limit (instead of one --trace file).
    #[arg(long, value_name = "DIR")]
    pub trace_dir: Option<PathBuf>,
    /// With --trace-dir: close a file at this size or age, or both, whichever comes first
    /// (512MB, 1h, 512MB,1h).
    #[arg(long, value_name = "LIMIT", default_value = "512MB,1h", requires = "trace_dir")]
    pub trace_rotate: String,
    /// With --trace-dir: remove the oldest files while the directory's trace files total more
    /// than this (e.g. 20GB; default: keep everything).
    #[arg(long, value_name = "SIZE", requires = "trace_dir")]
    pub trace_keep: Option<String>,
}

impl TraceDirFlags {
    /// The rotation asked for.
    pub fn rotation(&self) -> Result<Rotation> {
        let (max_bytes, max_age) =
            cldnav::trace::trace_dir::parse_rotate(&self.trace_rotate).map_err(|e| anyhow!("--trace-rotate: {e}"))?;
        let keep_bytes = self
            .trace_keep
            .as_deref()
            .map(cldnav::trace::trace_dir::parse_size)
            .transpose()
            .map_err(|e| anyhow!("--trace-keep: {e}"))?;
        let r = Rotation { max_bytes, max_age, keep_bytes };
        r.validate().map_err(|e| anyhow!("--trace-rotate/--trace-keep: {e}"))?;
        Ok(r)
    }

    /// The same flags, for a daemon this process starts.
    pub fn to_args(&self) -> Vec<OsString> {
        let Some(dir) = &self.trace_dir else { return Vec::new() };
        let mut args: Vec<OsString> =
            vec!["--trace-dir".into(), dir.into(), "--trace-rotate".into(), self.trace_rotate.clone().into()];
        if let Some(k) = &self.trace_keep {
            args.extend(["--trace-keep".into(), k.into()]);
        }
        args
    }
}
