//! The perception front's cost per scan (`cldnav bench perception`): the scenario's lidar
//! (`[robot.lidar]`; 720 beams on the built-in scenes) scanning at its rate from the robot of
//! the scenario's closed loop, among the scenario's movers (three on `factory-traffic`). The scans are cast first; only `Perception::process` is timed, with the
//! static map known (`mapped`) and without it (`unmapped`, every wall and rack a cluster), the
//! two alternated scan by scan in one run so that the machine's drift falls on both.

use std::time::Instant;

use serde::Serialize;

use super::machine::Machine;
use crate::scenario::Scenario;
use crate::sim::closed_loop::{run, RunLimits};
use crate::sim::lidar::{perception_for, Lidar};
use crate::sim::world::World;
use crate::stats::Percentiles;

/// The figures of one run.
#[derive(Debug, Clone, Serialize)]
pub struct PerceptionBench {
    /// What it ran on.
    pub machine: Machine,
    /// The scenario.
    pub scenario: String,
    /// Beams per scan.
    pub beams: usize,
    /// Movers in the scene.
    pub movers: usize,
    /// Scans timed (each twice: mapped and unmapped).
    pub scans: usize,
    /// `Perception::process` with the static map known, microseconds.
    pub mapped_us: Percentiles,
    /// The same without the map, microseconds.
    pub unmapped_us: Percentiles,
    /// Pieces published per scan with the map, mean.
    pub mapped_pieces: f64,
    /// Pieces published per scan without it, mean.
    pub unmapped_pieces: f64,
    /// Scans perception refused (either way).
    pub refused: usize,
}

/// Times every scan of the scenario's lidar along the scenario's closed loop (its scheme, the
/// truth given to the planner), at most `max_scans`.
pub fn measure(scenario: &Scenario, max_scans: usize) -> Result<PerceptionBench, cldnav_perception::SettingsError> {
    let world = World::new(scenario);
    let mut lidar = Lidar::of(scenario);
    let m = &scenario.mission;
    let run = run(scenario, &RunLimits::default(), |_, _, _| {});
    let (dt, rate) = (m.settings.step_s, lidar.spec().rate_hz);
    let driven = run.steps.len() as f64 * dt;
    let count = ((driven * rate) as usize).min(max_scans).max(1);
    let cast: Vec<(f64, cldnav_perception::SensorPose, Vec<f64>)> = (0..count)
        .map(|k| {
            let t = k as f64 / rate;
            // Where the robot was: the step under way, its control held since the step began.
            let pose = match run.steps.get((t / dt) as usize) {
                Some(s) => m.robot.kinematics.step(s.state, s.control, t - s.time_s),
                None => run.final_state,
            };
            let sensor = lidar.sensor_pose(pose);
            let ranges = lidar.cast(&world, t, sensor);
            (t, sensor, ranges)
        })
        .collect();
    let (mut mapped, mut unmapped) = (perception_for(scenario, true)?, perception_for(scenario, false)?);
    let (mut times, mut pieces) = ([Vec::new(), Vec::new()], [0usize, 0usize]);
    let mut refused = 0;
    for (t, sensor, ranges) in &cast {
        let scan = lidar.scan(ranges, *t);
        for (i, p) in [&mut mapped, &mut unmapped].into_iter().enumerate() {
            let start = Instant::now();
            let out = p.process(&scan, *sensor);
            times[i].push(start.elapsed().as_secs_f64() * 1e6);
            match out {
                Ok(o) => pieces[i] += o.polygons.len(),
                Err(_) => refused += 1,
            }
        }
    }
    let n = cast.len();
    Ok(PerceptionBench {
        machine: Machine::now(),
        scenario: m.name.clone(),
        beams: lidar.spec().beams,
        movers: scenario.movers.iter().filter(|m| m.is_some()).count(),
        scans: n,
        mapped_us: Percentiles::of(&times[0]),
        unmapped_us: Percentiles::of(&times[1]),
        mapped_pieces: pieces[0] as f64 / n as f64,
        unmapped_pieces: pieces[1] as f64 / n as f64,
        refused,
    })
}
