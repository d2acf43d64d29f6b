//! Pure mathematics of the robot and its world: no solver, no I/O.

pub mod channel;
pub mod geometry;
pub mod kinematics;
pub mod lanes;
pub mod learning;
pub mod motion;
