//! `trace export --format parquet`: the solves table and the plan-steps table of the CSV export,
//! plus `robot` and `file` columns, as Parquet (zstd), partitioned Hive-style:
//! `OUT/solves/robot=<id>/date=<yyyy-mm-dd>/<trace file>.parquet` and the same under
//! `OUT/plan_steps/`. One trace file at a time: a directory of a week is never in memory whole.
//!
//! Decisions: the parquet crate without arrow (its column writers need none of arrow's eleven
//! crates); the date is the UTC day of the record's stamp (simulated traces stamp from 0, so
//! they land on 1970-01-01); a pose or a clearance that does not exist is NULL, not NaN; `time`
//! is the stamp as a UTC timestamp, so `date_trunc('hour', time)` groups by the hour.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::{Compression, ZstdLevel};
use parquet::column::writer::ColumnWriter;
use parquet::data_type::ByteArray;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::parser::parse_message_type;

use super::reader::Trace;
use super::record::SolveRecord;
use crate::planner::PlanStatus;

/// Why the Parquet export failed.
#[derive(Debug, thiserror::Error)]
pub enum ParquetExportError {
    /// A file or directory could not be written.
    #[error("cannot write {path}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A `--robot` id that is not a partition value as it stands.
    #[error("robot id \"{0}\" is not 1 to 128 of A-Z a-z 0-9 . _ - (and not . or ..): a partition directory holds it as given")]
    Robot(String),
    /// The Parquet writer refused.
    #[error("writing {path} as Parquet")]
    Parquet {
        /// The path.
        path: PathBuf,
        /// The writer's error.
        source: parquet::errors::ParquetError,
    },
}

/// One value of a column.
enum Value {
    Int(i64),
    Real(Option<f64>),
    Text(Option<String>),
    Flag(bool),
}

/// A column's values, gathered.
enum Values {
    Int(Vec<i64>),
    Real(Vec<Option<f64>>),
    Text(Vec<Option<String>>),
    Flag(Vec<bool>),
}

impl Values {
    fn push(&mut self, v: Value) {
        match (self, v) {
            (Values::Int(c), Value::Int(x)) => c.push(x),
            (Values::Real(c), Value::Real(x)) => c.push(x),
            (Values::Text(c), Value::Text(x)) => c.push(x),
            (Values::Flag(c), Value::Flag(x)) => c.push(x),
            // The tables below pair each column with values of its own kind.
            _ => {}
        }
    }
}

/// A table: its Parquet schema and the function that gives a row's values in schema order.
struct Table<R> {
    schema: &'static str,
    row: fn(&R, &Context) -> Vec<Value>,
}

/// What every row of a file shares.
struct Context {
    robot: String,
    file: String,
}

const SOLVES: &str = "message solves {
    REQUIRED BYTE_ARRAY robot (STRING); REQUIRED BYTE_ARRAY file (STRING);
    REQUIRED INT64 plan_sequence; REQUIRED INT64 state_sequence; REQUIRED INT64 stamp_ns;
    REQUIRED INT64 time (TIMESTAMP(NANOS,true)); REQUIRED INT64 config_version;
    REQUIRED BYTE_ARRAY status (STRING); OPTIONAL BYTE_ARRAY reason (STRING);
    REQUIRED BYTE_ARRAY progress (STRING); REQUIRED BYTE_ARRAY seed (STRING);
    OPTIONAL DOUBLE x; OPTIONAL DOUBLE y; OPTIONAL DOUBLE theta;
    REQUIRED DOUBLE solve_ms; REQUIRED DOUBLE solver_ms; REQUIRED INT64 mm_iterations;
    REQUIRED INT64 ip_iterations; REQUIRED BOOLEAN converged;
    REQUIRED DOUBLE c0; REQUIRED DOUBLE c1; REQUIRED DOUBLE c2; REQUIRED DOUBLE c3;
    REQUIRED DOUBLE speed; REQUIRED DOUBLE smoothness; REQUIRED DOUBLE total;
    OPTIONAL DOUBLE min_clearance_m; REQUIRED INT64 obstacles; REQUIRED INT64 obstacles_in_reach;
    REQUIRED BOOLEAN detour; REQUIRED INT64 blocked_passages; REQUIRED INT64 repair_rounds;
    REQUIRED BOOLEAN deadline_cut_short; REQUIRED BOOLEAN deadline_overran; REQUIRED BOOLEAN plan_kept;
}";

fn solve_row(r: &&SolveRecord, c: &Context) -> Vec<Value> {
    let b = &r.brief;
    let o = &b.objective;
    let pose = r.state.map(|s| s.pose);
    let text = |s: &str| Value::Text(Some(s.to_string()));
    let reason = match &b.status {
        PlanStatus::BadInput(why) | PlanStatus::Stalled(why) | PlanStatus::Escape(why) => Some(why.clone()),
        _ => None,
    };
    vec![
        text(&c.robot),
        text(&c.file),
        Value::Int(r.plan_sequence as i64),
        Value::Int(r.state_sequence as i64),
        Value::Int(r.stamp_ns as i64),
        Value::Int(r.stamp_ns as i64),
        Value::Int(r.config_version as i64),
        text(b.status.name()),
        Value::Text(reason),
        text(b.progress.kind().name()),
        text(b.seed.name()),
        Value::Real(pose.map(|p| p[0])),
        Value::Real(pose.map(|p| p[1])),
        Value::Real(pose.map(|p| p[2])),
        Value::Real(Some(b.solve_ms)),
        Value::Real(Some(b.solver_ms)),
        Value::Int(b.mm_iterations as i64),
        Value::Int(b.ip_iterations as i64),
        Value::Flag(b.converged),
        Value::Real(Some(o.c0)),
        Value::Real(Some(o.c1)),
        Value::Real(Some(o.c2)),
        Value::Real(Some(o.c3)),
        Value::Real(Some(o.speed)),
        Value::Real(Some(o.smoothness)),
        Value::Real(Some(o.total)),
        Value::Real(b.min_clearance_m),
        Value::Int(r.obstacles.len() as i64),
        Value::Int(b.obstacles_in_reach as i64),
        Value::Flag(b.detour),
        Value::Int(b.blocked_passages as i64),
        Value::Int(b.repair_rounds as i64),
        Value::Flag(b.deadline.cut_short),
        Value::Flag(b.deadline.overran),
        Value::Flag(r.outcome.is_some()),
    ]
}

const PLAN_STEPS: &str = "message plan_steps {
    REQUIRED BYTE_ARRAY robot (STRING); REQUIRED BYTE_ARRAY file (STRING);
    REQUIRED INT64 plan_sequence; REQUIRED INT64 step; REQUIRED INT64 stamp_ns;
    REQUIRED DOUBLE x; REQUIRED DOUBLE y; REQUIRED DOUBLE theta;
    OPTIONAL DOUBLE v; OPTIONAL DOUBLE psi; OPTIONAL DOUBLE clearance_m;
}";

/// A plan step: its record and index.
struct Step<'a> {
    rec: &'a SolveRecord,
    h: usize,
}

fn step_row(s: &Step<'_>, c: &Context) -> Vec<Value> {
    let plan = s.rec.outcome.as_ref().map(|o| &o.plan);
    let state = plan.and_then(|p| p.states.get(s.h)).copied().unwrap_or([f64::NAN; 3]);
    let u = plan.and_then(|p| p.controls.get(s.h)).copied();
    let clearance = s.h.checked_sub(1).and_then(|i| plan.and_then(|p| p.clearance.get(i))).copied();
    vec![
        Value::Text(Some(c.robot.clone())),
        Value::Text(Some(c.file.clone())),
        Value::Int(s.rec.plan_sequence as i64),
        Value::Int(s.h as i64),
        Value::Int(s.rec.stamp_ns as i64),
        Value::Real(Some(state[0])),
        Value::Real(Some(state[1])),
        Value::Real(Some(state[2])),
        Value::Real(u.map(|u| u[0])),
        Value::Real(u.map(|u| u[1])),
        Value::Real(clearance.filter(|c| c.is_finite())),
    ]
}

/// The UTC day of a stamp, `yyyy-mm-dd`.
fn day(stamp_ns: u64) -> String {
    let t = chrono::DateTime::from_timestamp((stamp_ns / 1_000_000_000) as i64, (stamp_ns % 1_000_000_000) as u32);
    t.unwrap_or_default().format("%Y-%m-%d").to_string()
}

/// A Hive partition value: what a path segment may hold (no separators, no `=`).
fn partition_value(text: &str) -> String {
    let v: String =
        text.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect();
    if v.is_empty() || v.chars().all(|c| c == '.') {
        "unknown".into()
    } else {
        v
    }
}

/// Writes `rows` as one Parquet file at `path`.
fn write_table<R>(path: &Path, table: &Table<R>, rows: &[R], ctx: &Context) -> Result<(), ParquetExportError> {
    let pq = |source| ParquetExportError::Parquet { path: path.to_path_buf(), source };
    let schema = Arc::new(parse_message_type(table.schema).map_err(pq)?);
    let mut columns: Vec<Values> = schema
        .get_fields()
        .iter()
        .map(|f| match f.get_physical_type() {
            parquet::basic::Type::INT64 => Values::Int(Vec::new()),
            parquet::basic::Type::DOUBLE => Values::Real(Vec::new()),
            parquet::basic::Type::BOOLEAN => Values::Flag(Vec::new()),
            _ => Values::Text(Vec::new()),
        })
        .collect();
    for r in rows {
        for (col, v) in columns.iter_mut().zip((table.row)(r, ctx)) {
            col.push(v);
        }
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|source| ParquetExportError::Io { path: dir.to_path_buf(), source })?;
    }
    let file =
        std::fs::File::create(path).map_err(|source| ParquetExportError::Io { path: path.to_path_buf(), source })?;
    let level = ZstdLevel::try_new(3).map_err(pq)?;
    let props = Arc::new(WriterProperties::builder().set_compression(Compression::ZSTD(level)).build());
    let mut writer = SerializedFileWriter::new(file, schema, props).map_err(pq)?;
    let mut group = writer.next_row_group().map_err(pq)?;
    let mut values = columns.into_iter();
    while let Some(mut col) = group.next_column().map_err(pq)? {
        let v = values.next();
        write_column(col.untyped(), v).map_err(pq)?;
        col.close().map_err(pq)?;
    }
    group.close().map_err(pq)?;
    writer.close().map_err(pq)?;
    Ok(())
}

/// Definition levels of optional values (1 present, 0 null) and the present values.
fn present<T: Clone>(values: &[Option<T>]) -> (Vec<T>, Vec<i16>) {
    let levels = values.iter().map(|v| i16::from(v.is_some())).collect();
    (values.iter().flatten().cloned().collect(), levels)
}

fn write_column(w: &mut ColumnWriter<'_>, values: Option<Values>) -> parquet::errors::Result<()> {
    let mismatch = || parquet::errors::ParquetError::General("a column's values do not match its type".into());
    match (w, values) {
        (ColumnWriter::Int64ColumnWriter(w), Some(Values::Int(v))) => w.write_batch(&v, None, None).map(|_| ()),
        (ColumnWriter::BoolColumnWriter(w), Some(Values::Flag(v))) => w.write_batch(&v, None, None).map(|_| ()),
        (ColumnWriter::DoubleColumnWriter(w), Some(Values::Real(v))) => {
            let (vals, levels) = present(&v);
            let levels = w.get_descriptor().self_type().is_optional().then_some(levels.as_slice());
            w.write_batch(&vals, levels, None).map(|_| ())
        }
        (ColumnWriter::ByteArrayColumnWriter(w), Some(Values::Text(v))) => {
            let (vals, levels) = present(&v);
            let bytes: Vec<ByteArray> = vals.iter().map(|s| ByteArray::from(s.as_str())).collect();
            let levels = w.get_descriptor().self_type().is_optional().then_some(levels.as_slice());
            w.write_batch(&bytes, levels, None).map(|_| ())
        }
        _ => Err(mismatch()),
    }
}

/// Writes the Parquet tables of trace files into `out`, file by file.
pub struct ParquetExport {
    out: PathBuf,
    /// Robot id for files that name none (`--robot`), or for all of them when `force`.
    robot: Option<String>,
    /// Files written.
    pub written: Vec<PathBuf>,
    /// Rows written: solves, plan steps.
    pub rows: (usize, usize),
}

impl ParquetExport {
    /// Exports into `out`; `robot` overrides the robot id the traces record, and must be a
    /// partition value as it stands (an id a file records, the daemon's prefix, is written into
    /// the path with any other character as `_`; its `robot` column keeps it exactly).
    pub fn new(out: &Path, robot: Option<String>) -> Result<Self, ParquetExportError> {
        if let Some(r) = robot.as_deref().filter(|r| partition_value(r) != *r || r.len() > 128) {
            return Err(ParquetExportError::Robot(r.to_string()));
        }
        Ok(Self { out: out.to_path_buf(), robot, written: Vec::new(), rows: (0, 0) })
    }

    /// Adds one trace file, `file` its name (the `file` column and the Parquet file's stem).
    pub fn add(&mut self, t: &Trace, file: &str) -> Result<(), ParquetExportError> {
        let robot = self.robot.clone().or_else(|| t.robot.clone()).unwrap_or_else(|| "unknown".into());
        let ctx = Context { robot: robot.clone(), file: file.to_string() };
        let stem = Path::new(file).file_stem().map_or_else(|| "trace".into(), |s| s.to_string_lossy().into_owned());
        let mut days: BTreeMap<String, Vec<&SolveRecord>> = BTreeMap::new();
        for r in &t.solves {
            days.entry(day(r.stamp_ns)).or_default().push(r);
        }
        let part = |table: &str, date: &str| {
            self.out
                .join(table)
                .join(format!("robot={}", partition_value(&robot)))
                .join(format!("date={date}"))
                .join(format!("{}.parquet", partition_value(&stem)))
        };
        for (date, recs) in &days {
            let path = part("solves", date);
            write_table(&path, &Table { schema: SOLVES, row: solve_row }, recs, &ctx)?;
            self.written.push(path);
            self.rows.0 += recs.len();
            let steps: Vec<Step<'_>> = recs
                .iter()
                .flat_map(|r| {
                    (0..r.outcome.as_ref().map_or(0, |o| o.plan.states.len())).map(move |h| Step { rec: r, h })
                })
                .collect();
            if !steps.is_empty() {
                let path = part("plan_steps", date);
                write_table(&path, &Table { schema: PLAN_STEPS, row: step_row }, &steps, &ctx)?;
                self.written.push(path);
                self.rows.1 += steps.len();
            }
        }
        Ok(())
    }
}
