//! The closed-loop simulator: the planner in the loop with the exact robot model and the true
//! channel.

pub mod closed_loop;
pub mod ledger;
