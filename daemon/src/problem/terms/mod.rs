//! One file per cost term or constraint family. Each stamps its own rows into the program and,
//! for a cost, evaluates its true value at a trajectory.
//!
//! Normalisation (so that a weight of 1 is a comparable pull): every cost is a mean over the
//! horizon's steps; positions in metres, speeds in m/s, rates in bit/s/Hz; the learning term
//! is divided by a scale that makes its gradient, at the mission's start, equal on average to
//! the rate term's (see [`learning`]).

pub mod collision_dual;
pub mod dynamics;
pub mod input_bounds;
pub mod learning;
pub mod link_rate;
pub mod point_mass;
pub mod rate;
pub mod safety_distance;
pub mod smoothness;
pub mod speed;
pub mod terminal;
pub mod tracking;
pub mod trust_region;
