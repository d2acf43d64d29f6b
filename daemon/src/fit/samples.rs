//! The two measurement files the fits read (documented in `docs/fitting.md`):
//!
//! - channel samples, columns `x, y, sensor, rx_dbm`: a position in metres, the name of the
//!   sensor heard, and the received signal power in dBm (after combining over the server's
//!   antennas, so that `rx_dbm - noise_dbm` is the SNR in dB that [`Sensor::snr`] models);
//! - learning results, columns `model, samples, error`: an edge model's name, the number of
//!   training samples, and its classification error (a fraction, not a percentage).
//!
//! Every error names the line of the file it is about.

use std::fmt::Write as _;

use thiserror::Error;

use super::table::{Table, TableError};
use crate::model::channel::Sensor;
use crate::model::geometry::Vec2;

/// Columns of a channel-samples file.
pub const CHANNEL_COLUMNS: &[&str] = &["x", "y", "sensor", "rx_dbm"];
/// Columns of a learning-results file.
pub const LEARNING_COLUMNS: &[&str] = &["model", "samples", "error"];
/// Samples closer than this to their sensor (metres) are refused: `log r` is undefined at 0.
pub const MIN_SAMPLE_RANGE_M: f64 = 1e-3;

/// Why a measurement file cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SampleError {
    /// The file is not a well-formed table (see [`TableError`]; each names the line).
    #[error(transparent)]
    Table(#[from] TableError),
    /// A sensor name that the scenario does not have.
    #[error("line {line}: unknown sensor \"{name}\" (the scenario has {known})")]
    UnknownSensor {
        /// The record's line.
        line: usize,
        /// The name as written.
        name: String,
        /// The scenario's sensor names, comma separated.
        known: String,
    },
    /// A sample at (or within [`MIN_SAMPLE_RANGE_M`] of) its sensor.
    #[error(
        "line {line}: the sample is {range_m} m from sensor \"{sensor}\" (at least {MIN_SAMPLE_RANGE_M} m needed)"
    )]
    AtSensor {
        /// The record's line.
        line: usize,
        /// The sensor.
        sensor: String,
        /// The distance.
        range_m: f64,
    },
    /// A value that must be positive is not.
    #[error("line {line}: column \"{column}\" must be positive, got {value}")]
    NotPositive {
        /// The record's line.
        line: usize,
        /// The column.
        column: String,
        /// The value.
        value: f64,
    },
}

/// One received-power measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelSample {
    /// 1-based line in the file (0 for samples that were never in a file).
    pub line: usize,
    /// Where the robot was, metres.
    pub position: Vec2,
    /// Index of the sensor heard, in the scenario's order.
    pub sensor: usize,
    /// Received signal power, dBm.
    pub rx_dbm: f64,
}

/// One learning-curve point: model `model` trained on `samples` samples has error `error`.
#[derive(Debug, Clone, PartialEq)]
pub struct LearningResult {
    /// 1-based line in the file.
    pub line: usize,
    /// The model's name.
    pub model: String,
    /// Training samples `n` (> 0).
    pub samples: f64,
    /// Classification error `Psi(n)` (> 0).
    pub error: f64,
}

/// Reads channel samples, resolving sensor names against `sensors`.
pub fn parse_channel_samples(text: &str, sensors: &[Sensor]) -> Result<Vec<ChannelSample>, SampleError> {
    let table = Table::parse(text, CHANNEL_COLUMNS)?;
    let c = CHANNEL_COLUMNS;
    table
        .records
        .iter()
        .map(|r| {
            let x = r.number(0, c)?;
            let y = r.number(1, c)?;
            let name = r.text(2, c)?;
            let sensor = sensors.iter().position(|s| s.name == name).ok_or_else(|| SampleError::UnknownSensor {
                line: r.line,
                name: name.to_string(),
                known: sensors.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", "),
            })?;
            let rx_dbm = r.number(3, c)?;
            let position = Vec2::new(x, y);
            let range_m = (position - sensors[sensor].position).norm();
            if range_m < MIN_SAMPLE_RANGE_M {
                return Err(SampleError::AtSensor { line: r.line, sensor: name.to_string(), range_m });
            }
            Ok(ChannelSample { line: r.line, position, sensor, rx_dbm })
        })
        .collect()
}

/// Writes channel samples in the format [`parse_channel_samples`] reads (header first).
pub fn format_channel_samples(samples: &[ChannelSample], sensors: &[Sensor]) -> String {
    let mut out = CHANNEL_COLUMNS.join(",");
    out.push('\n');
    for s in samples {
        let _ = writeln!(out, "{:.4},{:.4},{},{:.4}", s.position.x, s.position.y, sensors[s.sensor].name, s.rx_dbm);
    }
    out
}

/// Reads learning results; `samples` and `error` must be positive.
pub fn parse_learning_results(text: &str) -> Result<Vec<LearningResult>, SampleError> {
    let table = Table::parse(text, LEARNING_COLUMNS)?;
    let c = LEARNING_COLUMNS;
    table
        .records
        .iter()
        .map(|r| {
            let model = r.text(0, c)?.to_string();
            let samples = r.number(1, c)?;
            let error = r.number(2, c)?;
            for (i, v) in [(1, samples), (2, error)] {
                if v <= 0.0 {
                    return Err(SampleError::NotPositive { line: r.line, column: c[i].to_string(), value: v });
                }
            }
            Ok(LearningResult { line: r.line, model, samples, error })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::channel::PathLoss;

    fn sensors() -> Vec<Sensor> {
        ["s1", "s2"]
            .iter()
            .enumerate()
            .map(|(i, n)| Sensor {
                name: n.to_string(),
                position: Vec2::new(i as f64 * 10.0, 0.0),
                power_w: 0.02,
                model: 0,
                default_loss: PathLoss { beta: 1e-3, alpha: 2.0 },
                regions: vec![],
            })
            .collect()
    }

    #[test]
    fn reads_what_it_writes() {
        let s = sensors();
        let text = "sensor,rx_dbm,x,y\ns2,-61.5,3,4\n# note\ns1, -50 ,1.5,2\n";
        let samples = parse_channel_samples(text, &s).unwrap();
        assert_eq!(samples.len(), 2);
        assert_eq!(samples[0], ChannelSample { line: 2, position: Vec2::new(3.0, 4.0), sensor: 1, rx_dbm: -61.5 });
        assert_eq!(samples[1].line, 4);
        let again = parse_channel_samples(&format_channel_samples(&samples, &s), &s).unwrap();
        assert_eq!(
            again.iter().map(|a| (a.position, a.sensor, a.rx_dbm)).collect::<Vec<_>>(),
            samples.iter().map(|a| (a.position, a.sensor, a.rx_dbm)).collect::<Vec<_>>()
        );
    }

    /// The four malformations the issue names, and two more, each with the line in the message.
    #[test]
    fn malformed_channel_files_name_the_line() {
        let s = sensors();
        let cases = [
            ("", "line 0: the file is empty"),
            ("x,y,sensor\n1,2,s1\n", "line 1: missing column \"rx_dbm\""),
            ("x,y,sensor,rx_dbm\n1,2,s1,-50\n1,two,s1,-50\n", "line 3: column \"y\": \"two\" is not a number"),
            (
                "x,y,sensor,rx_dbm\n1,2,s1,-50\n\n1,2,s9,-50\n",
                "line 4: unknown sensor \"s9\" (the scenario has s1, s2)",
            ),
            ("x,y,sensor,rx_dbm\n1,2,s1,nan\n", "line 2: column \"rx_dbm\": nan is not a finite number"),
            ("x,y,sensor,rx_dbm\n0,0,s1,-50\n", "line 2: the sample is 0 m from sensor \"s1\""),
        ];
        for (text, message) in cases {
            let e = parse_channel_samples(text, &s).unwrap_err().to_string();
            assert!(e.starts_with(message), "{text:?}: got \"{e}\", expected \"{message}...\"");
        }
    }

    #[test]
    fn learning_results_must_be_positive() {
        let r = parse_learning_results("model,samples,error\ncnn,100,0.3\nsvm,200,0.1\n").unwrap();
        assert_eq!(r[1], LearningResult { line: 3, model: "svm".into(), samples: 200.0, error: 0.1 });
        let e = parse_learning_results("model,samples,error\ncnn,100,0.3\ncnn,0,0.2\n").unwrap_err();
        assert_eq!(e, SampleError::NotPositive { line: 3, column: "samples".into(), value: 0.0 });
        let e = parse_learning_results("model,samples,error\ncnn,100,abc\n").unwrap_err();
        assert!(e.to_string().starts_with("line 2: column \"error\""), "{e}");
    }
}
