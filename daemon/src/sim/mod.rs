//! The closed-loop simulator: the planner in the loop with the exact robot model and the true
//! channel, the numbers of a run, and the reports (tables and figures) of a comparison or a
//! weight sweep.

pub mod closed_loop;
pub mod figures;
pub mod report;
pub mod summary;
pub mod sweep;
