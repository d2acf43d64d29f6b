//! One file per cost term or constraint family. Each stamps its own rows into the program and,
//! for a cost, evaluates its true value at a trajectory.
//!
//! Normalisation (so that a weight of 1 is a comparable pull): every cost is a mean over the
//! horizon's steps; positions in metres, speeds in m/s, rates in bit/s/Hz; the learning term
//! is divided by a scale that makes its gradient, at the mission's start, equal on average to
//! the rate term's (see `learning.rs`).

mod collision_dual;
mod dynamics;
mod input_bounds;
mod learning;
mod link_rate;
mod point_mass;
mod rate;
mod safety_distance;
mod smoothness;
mod speed;
mod terminal;
mod tracking;
mod trust_region;

pub(crate) use collision_dual::CollisionDual;
pub(crate) use dynamics::Dynamics;
pub(crate) use input_bounds::InputBounds;
pub(crate) use learning::{learning_scale, Learning};
pub(crate) use link_rate::LinkRate;
pub(crate) use point_mass::PointMass;
pub(crate) use rate::Rate;
pub(crate) use safety_distance::SafetyDistance;
pub(crate) use smoothness::Smoothness;
pub(crate) use speed::Speed;
pub(crate) use terminal::Terminal;
pub(crate) use tracking::Tracking;
pub(crate) use trust_region::TrustRegionBox;
