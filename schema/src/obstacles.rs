//! The obstacle sample (perception to daemon): the current set of convex polygons, each with
//! its motion.
//!
//! Version 2 of both types added the motion (`/1` had none): a client built against `/1`
//! fails to connect instead of misreading the layout.

use crate::capacity::{MAX_OBSTACLES, MAX_VERTICES};
use crate::motion::MotionWire;
use iceoryx2::prelude::*;

/// One convex polygon and how it moves.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cldnav::PolygonWire/2")]
pub struct PolygonWire {
    /// Vertices in use (3 to [`MAX_VERTICES`]).
    pub vertex_count: u32,
    /// Zero.
    pub reserved: u32,
    /// Vertices `[x, y]`, metres, either orientation; entries past `vertex_count` are ignored.
    pub vertices: [[f64; 2]; MAX_VERTICES],
    /// Its motion at the sample's stamp (all zero: static).
    pub motion: MotionWire,
}

impl PolygonWire {
    /// The vertices in use (clamped to the capacity; validation refuses counts above it).
    pub fn used(&self) -> &[[f64; 2]] {
        &self.vertices[..(self.vertex_count as usize).min(MAX_VERTICES)]
    }
}

/// The current obstacles.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cldnav::ObstacleSample/2")]
pub struct ObstacleSample {
    /// Publisher instance, as in the state sample.
    pub epoch: u64,
    /// Increases by one per sample of this epoch.
    pub sequence: u64,
    /// Perception time, ns since the Unix epoch.
    pub stamp_ns: u64,
    /// Polygons in use (0 to [`MAX_OBSTACLES`]).
    pub count: u32,
    /// Zero.
    pub reserved: u32,
    /// The polygons; entries past `count` are ignored.
    pub polygons: [PolygonWire; MAX_OBSTACLES],
}

impl ObstacleSample {
    /// The polygons in use (clamped to the capacity; validation refuses counts above it).
    pub fn used(&self) -> &[PolygonWire] {
        &self.polygons[..(self.count as usize).min(MAX_OBSTACLES)]
    }

    /// Fills the sample from polygons given as vertex lists, all static; refuses more than the
    /// capacities.
    pub fn fill(&mut self, polygons: &[Vec<[f64; 2]>]) -> Result<(), crate::validate::InputError> {
        self.fill_moving(polygons, &[])
    }

    /// Fills the sample from polygons given as vertex lists and their motions (`motions` empty:
    /// all static; otherwise one per polygon); refuses more than the capacities and a motion
    /// list of another length.
    pub fn fill_moving(
        &mut self,
        polygons: &[Vec<[f64; 2]>],
        motions: &[MotionWire],
    ) -> Result<(), crate::validate::InputError> {
        if !motions.is_empty() && motions.len() != polygons.len() {
            return Err(crate::validate::InputError::MotionCount { motions: motions.len(), polygons: polygons.len() });
        }
        if polygons.len() > MAX_OBSTACLES {
            return Err(crate::validate::InputError::TooManyObstacles(polygons.len()));
        }
        for (i, p) in polygons.iter().enumerate() {
            if p.len() > MAX_VERTICES {
                return Err(crate::validate::InputError::TooManyVertices { obstacle: i, count: p.len() });
            }
        }
        self.count = polygons.len() as u32;
        for (i, (slot, p)) in self.polygons.iter_mut().zip(polygons).enumerate() {
            slot.vertex_count = p.len() as u32;
            slot.vertices[..p.len()].copy_from_slice(p);
            slot.motion = motions.get(i).copied().unwrap_or(MotionWire::STATIC);
        }
        Ok(())
    }
}
