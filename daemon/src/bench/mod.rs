//! The bench wing: the workloads behind `cldnav bench` and its subcommands, shared with the
//! criterion benchmarks (`benches/replan.rs`).
//!
//! - [`replan`]: replan timing on `factory` (cold, warm along a closed loop, growth with the
//!   horizon and the obstacles) and the trace writer's overhead (`cldnav bench`);
//! - [`profile`]: every closed-loop replan re-solved from its warm start, slowest first
//!   (`cldnav bench profile`);
//! - [`solver_settings`]: dumped conic programs re-solved under Clarabel setting variants
//!   (`cldnav bench solver-settings`);
//! - [`ipc`]: the plan type's round trip between two processes (`cldnav bench ipc`);
//! - [`perception`]: the perception front's cost per lidar scan (`cldnav bench perception`);
//! - [`machine`]: the CPU model, load and build profile every report names.
//!
//! Percentiles come from [`crate::stats`].

pub mod ipc;
pub mod machine;
pub mod perception;
pub mod profile;
pub mod replan;
pub mod solver_settings;
