//! What a benchmark figure was measured on: the CPU model, its cores and clock, the load at the
//! start and the build profile, so that two runs on two machines can be compared honestly.
//!
//! Read from Linux's `/proc/cpuinfo` and `/proc/loadavg`; on another system, or where a field is
//! missing, the field says `unknown` / is absent rather than failing the benchmark.

use serde::Serialize;

/// The machine and build a benchmark ran on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Machine {
    /// CPU model name (`model name` of `/proc/cpuinfo`), `unknown` where not available.
    pub cpu_model: String,
    /// CPU family / model / stepping numbers, e.g. `6/143/8`: two machines that print the same
    /// marketing name (virtual machines often print just "Intel Xeon Processor") can differ here.
    pub cpu_id: String,
    /// Logical CPUs available to this process.
    pub cpus: usize,
    /// Clock of the first CPU as the kernel reports it, MHz (absent where not reported).
    pub mhz: Option<f64>,
    /// One-minute load average when the benchmark started (absent where not reported).
    pub load_average_1m: Option<f64>,
    /// `release` or `debug` (`debug` here is opt-level 2 with debug assertions; figures in the
    /// README are release figures).
    pub profile: &'static str,
}

impl Machine {
    /// The machine as it is now.
    pub fn now() -> Self {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let loadavg = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
        Self::parse(&cpuinfo, &loadavg)
    }

    /// The machine described by the texts of `/proc/cpuinfo` and `/proc/loadavg`.
    pub fn parse(cpuinfo: &str, loadavg: &str) -> Self {
        let field = |name: &str| {
            cpuinfo.lines().find_map(|l| {
                let (k, v) = l.split_once(':')?;
                (k.trim() == name).then(|| v.trim().to_string())
            })
        };
        let id = ["cpu family", "model", "stepping"].map(|f| field(f).unwrap_or_else(|| "?".into())).join("/");
        Self {
            cpu_model: field("model name").unwrap_or_else(|| "unknown".into()),
            cpu_id: id,
            cpus: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
            mhz: field("cpu MHz").and_then(|v| v.parse().ok()),
            load_average_1m: loadavg.split_whitespace().next().and_then(|v| v.parse().ok()),
            profile: if cfg!(debug_assertions) { "debug" } else { "release" },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_fields_it_needs() {
        let info = "processor\t: 0\ncpu family\t: 6\nmodel\t\t: 143\nmodel name\t: Intel(R) Xeon(R) Processor\n\
                    stepping\t: 8\ncpu MHz\t\t: 2599.998\nprocessor\t: 1\nmodel name\t: Intel(R) Xeon(R) Processor\n";
        let m = Machine::parse(info, "0.52 0.40 0.33 1/200 12345\n");
        assert_eq!(m.cpu_model, "Intel(R) Xeon(R) Processor");
        assert_eq!(m.cpu_id, "6/143/8");
        assert_eq!(m.mhz, Some(2599.998));
        assert_eq!(m.load_average_1m, Some(0.52));
    }

    #[test]
    fn missing_fields_are_unknown_not_errors() {
        let m = Machine::parse("", "");
        assert_eq!(m.cpu_model, "unknown");
        assert_eq!(m.cpu_id, "?/?/?");
        assert_eq!((m.mhz, m.load_average_1m), (None, None));
    }
}
