//! The simulated world and what drives in it: the closed-loop simulator (the planner in the loop
//! with the exact robot model and the true channel), the demo's robot (a client of the daemon),
//! the numbers of a run, and the reports (tables and figures) of a comparison or a weight sweep.

pub mod campaign;
pub mod closed_loop;
pub mod continuous;
pub mod demo;
pub mod estimate_error;
pub(crate) mod figures;
mod figures_movers;
pub mod hindsight;
mod learning_report;
pub mod lidar;
mod lidar_report;
pub mod report;
pub mod summary;
pub mod sweep;
pub mod traffic;
pub mod world;

pub use figures::FigureError;
