//! The schema's validation of incoming samples on raw bytes: the bytes are laid over the whole
//! `#[repr(C)]` state and obstacle samples, field by field (every field is an integer or a float,
//! so every bit pattern is a value), and validated as the daemon does; what passes becomes the
//! planner's polygons and is measured against the robot at the sampled pose.
#![no_main]

use cldnav::model::geometry::{separation, ConvexPolygon2, Pose2, Vec2};
use cldnav_schema::capacity::{MAX_OBSTACLES, MAX_VERTICES};
use cldnav_schema::obstacles::{ObstacleSample, PolygonWire};
use cldnav_schema::state::StateSample;
use cldnav_schema::validate;
use libfuzzer_sys::fuzz_target;

/// Reads the input as a stream of little-endian words, zeros after its end.
struct Words<'a>(&'a [u8]);

impl Words<'_> {
    fn u64(&mut self) -> u64 {
        let mut b = [0u8; 8];
        let n = self.0.len().min(8);
        b[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        u64::from_le_bytes(b)
    }
    fn f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
    fn u32(&mut self) -> u32 {
        self.u64() as u32
    }
}

fuzz_target!(|data: &[u8]| {
    let mut w = Words(data);
    let state = StateSample {
        epoch: w.u64(),
        sequence: w.u64(),
        stamp_ns: w.u64(),
        pose: [w.f64(), w.f64(), w.f64()],
        control: [w.f64(), w.f64()],
    };
    let state_ok = validate::state(&state).is_ok();
    let mut o = ObstacleSample {
        epoch: w.u64(),
        sequence: w.u64(),
        stamp_ns: w.u64(),
        count: w.u32(),
        reserved: 0,
        polygons: [PolygonWire::default(); MAX_OBSTACLES],
    };
    for p in o.polygons.iter_mut().take(MAX_OBSTACLES) {
        if w.0.is_empty() {
            break;
        }
        p.vertex_count = w.u32();
        for v in p.vertices.iter_mut().take(MAX_VERTICES) {
            *v = [w.f64(), w.f64()];
        }
    }
    if validate::obstacles(&o).is_err() || !state_ok {
        return;
    }
    let Ok(robot) = ConvexPolygon2::rectangle(Vec2::zeros(), Vec2::new(0.6, 0.4), 0.0) else { return };
    let pose = Pose2::new(state.pose[0], state.pose[1], state.pose[2]);
    for p in o.used() {
        let pts: Vec<Vec2> = p.used().iter().map(|v| Vec2::new(v[0], v[1])).collect();
        if let Ok(poly) = ConvexPolygon2::new(&pts) {
            let _ = separation(&robot, pose, &poly);
        }
    }
});
