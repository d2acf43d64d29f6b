//! The obstacle sample (perception to daemon): the current set of convex polygons.

use crate::capacity::{MAX_OBSTACLES, MAX_VERTICES};
use iceoryx2::prelude::*;

/// One convex polygon.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cldnav::PolygonWire/1")]
pub struct PolygonWire {
    /// Vertices in use (3 to [`MAX_VERTICES`]).
    pub vertex_count: u32,
    /// Zero.
    pub reserved: u32,
    /// Vertices `[x, y]`, metres, either orientation; entries past `vertex_count` are ignored.
    pub vertices: [[f64; 2]; MAX_VERTICES],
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
#[type_name("cldnav::ObstacleSample/1")]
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

    /// Fills the sample from polygons given as vertex lists; refuses more than the capacities.
    pub fn fill(&mut self, polygons: &[Vec<[f64; 2]>]) -> Result<(), crate::validate::InputError> {
        if polygons.len() > MAX_OBSTACLES {
            return Err(crate::validate::InputError::TooManyObstacles(polygons.len()));
        }
        for (i, p) in polygons.iter().enumerate() {
            if p.len() > MAX_VERTICES {
                return Err(crate::validate::InputError::TooManyVertices { obstacle: i, count: p.len() });
            }
        }
        self.count = polygons.len() as u32;
        for (slot, p) in self.polygons.iter_mut().zip(polygons) {
            slot.vertex_count = p.len() as u32;
            slot.vertices[..p.len()].copy_from_slice(p);
        }
        Ok(())
    }
}
