//! cldnav: a receding-horizon planner for a robot that collects data from wireless sensors on
//! its way (communication-and-learning dual-driven navigation), solved as a sequence of convex
//! conic programs with Clarabel and certified against the true shapes with parry.
//!
//! Layers, bottom up: [`model`] (pure math), [`problem`] (the conic program and its terms),
//! [`planner`] (MM loop, guide, verification, schemes), [`scenario`] (the TOML format and the
//! built-in scenes), [`sim`] (the closed-loop simulator and the comparison's reports). Nothing
//! below imports upward.
#![deny(missing_docs)]

pub mod bench;
pub mod demo;
pub mod fit;
pub mod model;
pub mod planner;
pub mod problem;
pub mod scenario;
pub mod service;
pub mod sim;
pub mod stats;
pub mod trace;
