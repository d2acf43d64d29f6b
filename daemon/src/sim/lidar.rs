//! A simulated 2D lidar, and the closed loop's obstacles taken from it through the perception
//! crate instead of from the truth (`sim --perception lidar`, `demo --perception lidar`).
//!
//! The lidar is the scenario's `[robot.lidar]` ([`LidarSpec`]). It scans at its own rate, on
//! the clock (scan `k` at `k / rate_hz`), whatever the replan rate: between two replans the
//! robot's pose at each scan's time is where the control it holds takes it. Each scan casts its
//! beams against every obstacle where the world has it at that moment, movers included; the
//! nearest hit is the beam's range, occlusion included, with Gaussian range noise; no hit within
//! the maximum range is no return. The scan goes through `cldnav_perception` with the
//! scenario's static obstacles as its known map. The planner gets the map (a robot has one) and
//! what perception made of the newest scan, stamped with that scan's time (the planner predicts
//! the movers on from there). Unmapped, it gets only what perception made of the scan. No true
//! mover shape and no true velocity reaches it. The world's collision check stays against the
//! truth.

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::{Ray, RayCast};
use rand::rngs::Xoshiro256PlusPlus;
use rand::SeedableRng;

use serde::Serialize;

use super::estimate_error::{EstimateLog, MoverEstimate, Phantoms};
use super::world::{standard_normal, World};
use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::model::kinematics::{Control, Kinematics, State};
use crate::model::motion::ObstacleMotion;
use crate::scenario::lidar::LidarSpec;
use crate::scenario::Scenario;
use cldnav_perception::{Perception, PerceptionSettings, Scan, SensorPose, SettingsError, StaticMap};

/// The lidar's beams cast against the world.
pub struct Lidar {
    spec: LidarSpec,
    rng: Xoshiro256PlusPlus,
}

impl Lidar {
    /// The scenario's lidar, its noise seeded by the scenario's seed.
    pub fn of(scenario: &Scenario) -> Self {
        Self { spec: scenario.lidar, rng: Xoshiro256PlusPlus::seed_from_u64(scenario.seed) }
    }

    /// The lidar's spec.
    pub fn spec(&self) -> &LidarSpec {
        &self.spec
    }

    /// Where the sensor is with the robot at `pose`.
    pub fn sensor_pose(&self, pose: State) -> SensorPose {
        let [mx, my, mt] = self.spec.mounting;
        let (s, c) = pose[2].sin_cos();
        SensorPose { x: pose[0] + c * mx - s * my, y: pose[1] + s * mx + c * my, theta: pose[2] + mt }
    }

    /// The ranges of one scan from `sensor` against the world at `t` (infinite: no return).
    pub fn cast(&mut self, world: &World<'_>, t: f64, sensor: SensorPose) -> Vec<f64> {
        let shapes = world.obstacles_at(t);
        let identity = Pose::new(Vector::ZERO, 0.0);
        let origin = Vector::new(sensor.x, sensor.y);
        let step = self.increment();
        (0..self.spec.beams)
            .map(|i| {
                let a = sensor.theta - 0.5 * self.spec.field_of_view + i as f64 * step;
                let ray = Ray::new(origin, Vector::new(a.cos(), a.sin()));
                let hit = shapes
                    .iter()
                    .filter_map(|o| o.shape().cast_ray(&identity, &ray, self.spec.max_range, true))
                    .fold(f64::INFINITY, f64::min);
                if hit.is_finite() {
                    (hit + self.spec.range_noise * standard_normal(&mut self.rng)).max(0.0)
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }

    /// The scan message of `ranges` taken at `t`.
    pub fn scan<'r>(&self, ranges: &'r [f64], t: f64) -> Scan<'r> {
        Scan {
            ranges,
            angle_min: -0.5 * self.spec.field_of_view,
            angle_increment: self.increment(),
            range_min: 0.0,
            range_max: self.spec.max_range,
            stamp_s: t,
        }
    }

    /// The angle between beams: the field of view over the beam count (a full turn's beams
    /// spread over it; a narrower field's last beam one increment short of its edge).
    fn increment(&self) -> f64 {
        self.spec.field_of_view / self.spec.beams as f64
    }
}

/// The perception front for the scenario's lidar, the scenario's static obstacles its map when
/// `mapped`; refused when the range noise is not a valid perception setting.
pub fn perception_for(scenario: &Scenario, mapped: bool) -> Result<Perception, SettingsError> {
    let raw: Vec<Vec<[f64; 2]>> =
        known_map(scenario, mapped).iter().map(|o| o.vertices().iter().map(|v| [v.x, v.y]).collect()).collect();
    // The scenario's polygons passed the same check when the scenario was loaded.
    let known = StaticMap::new(&raw).unwrap_or_default();
    // A noiseless simulated lidar still needs pieces of some thickness (perception's range).
    let settings =
        PerceptionSettings { range_sigma: scenario.lidar.range_noise.max(1e-4), ..PerceptionSettings::default() };
    Ok(Perception::new(settings)?.with_map(known))
}

/// What a lidar run's scans came to.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LidarReport {
    /// Scans taken.
    pub scans: u64,
    /// Scans perception refused.
    pub refused_scans: usize,
    /// Pieces the planner's polygon check refused.
    pub refused_pieces: usize,
    /// Each mover's velocity estimates against the truth.
    pub movers: Vec<MoverEstimate>,
    /// Pieces published as moving that lie on no mover.
    pub phantoms: Phantoms,
}

/// The robot's known map: the scenario's static obstacles when `mapped`, else nothing.
fn known_map(scenario: &Scenario, mapped: bool) -> Vec<ConvexPolygon2> {
    if mapped {
        scenario.static_obstacles()
    } else {
        Vec::new()
    }
}

/// What the planner is told of the obstacles, from the lidar.
pub struct LidarSensing {
    lidar: Lidar,
    /// The robot's, for where it is between replans.
    kinematics: Kinematics,
    perception: Perception,
    map: Vec<ConvexPolygon2>,
    /// The index of the next scan (taken at `next / rate_hz`).
    next: u64,
    /// What perception made of the newest scan, and its time.
    seen: (Vec<ConvexPolygon2>, Vec<ObstacleMotion>, f64),
    /// Pieces perception made that the planner's polygon check refused (counted, not planned).
    refused: usize,
    /// Scans perception refused (counted; the pieces of the scan before stand).
    refused_scans: usize,
    /// Each mover's estimated velocity against its true one, scan by scan.
    estimates: EstimateLog,
}

impl LidarSensing {
    /// The scenario's lidar on its robot, the scenario's static obstacles its map when `mapped`.
    pub fn new(scenario: &Scenario, mapped: bool) -> Result<Self, SettingsError> {
        Ok(Self {
            lidar: Lidar::of(scenario),
            kinematics: scenario.mission.robot.kinematics,
            perception: perception_for(scenario, mapped)?,
            map: known_map(scenario, mapped),
            next: 0,
            seen: (Vec::new(), Vec::new(), 0.0),
            refused: 0,
            refused_scans: 0,
            estimates: EstimateLog::new(scenario),
        })
    }

    /// Takes the scans of a step of `dt` seconds that ends at `t`, the robot having held
    /// `control` from `from`: each where that took it by the scan's time.
    pub fn scan_through_step(&mut self, world: &World<'_>, t: f64, from: State, control: Control, dt: f64) {
        let kinematics = self.kinematics;
        self.scan_until(world, t, |ts| kinematics.step(from, control, (ts - (t - dt)).max(0.0)));
    }

    /// Takes every scan due by time `t` (a millisecond's slack for the clock's rounding), the
    /// robot at `pose_at(scan time)` for each.
    pub fn scan_until(&mut self, world: &World<'_>, t: f64, mut pose_at: impl FnMut(f64) -> State) {
        loop {
            let at = self.next as f64 / self.lidar.spec.rate_hz;
            if at > t + 1e-3 {
                return;
            }
            self.next += 1;
            self.take(world, at, pose_at(at));
        }
    }

    /// The map and what perception made of the newest scan, and that scan's time (`t` before
    /// the first scan).
    pub fn obstacles(&self, t: f64) -> (Vec<ConvexPolygon2>, Vec<ObstacleMotion>, f64) {
        let (pieces, motions, at) = &self.seen;
        let mut obstacles = self.map.clone();
        obstacles.extend(pieces.iter().cloned());
        let mut all = vec![ObstacleMotion::STATIC; self.map.len()];
        all.extend(motions.iter().copied());
        (obstacles, all, if self.next == 0 { t } else { *at })
    }

    /// What the run's scans came to.
    pub fn report(&self) -> LidarReport {
        LidarReport {
            scans: self.next,
            refused_scans: self.refused_scans,
            refused_pieces: self.refused,
            movers: self.estimates.report(),
            phantoms: self.estimates.phantoms(),
        }
    }

    fn take(&mut self, world: &World<'_>, t: f64, pose: State) {
        let sensor = self.lidar.sensor_pose(pose);
        let ranges = self.lidar.cast(world, t, sensor);
        let Ok(out) = self.perception.process(&self.lidar.scan(&ranges, t), sensor) else {
            self.refused_scans += 1;
            return;
        };
        let (mut pieces, mut motions) = (Vec::new(), Vec::new());
        for (p, m) in out.polygons.iter().zip(&out.motions) {
            let vertices: Vec<Vec2> = p.iter().map(|v| Vec2::new(v[0], v[1])).collect();
            match ConvexPolygon2::new(&vertices) {
                Ok(poly) => {
                    pieces.push(poly);
                    motions.push(ObstacleMotion {
                        velocity: Vec2::new(m.vx, m.vy),
                        yaw_rate: m.yaw_rate,
                        growth: m.growth,
                    });
                }
                Err(_) => self.refused += 1,
            }
        }
        self.estimates.record(world, t, &pieces, &motions);
        self.seen = (pieces, motions, t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scans fall on the lidar's clock, not the replans': at 10 Hz with a replan every 0.2 s
    /// two scans a replan, at k / 10 s, each from the pose asked for its own time; at 3 Hz the
    /// obstacles are stamped with the newest scan's time, before the replan's.
    #[test]
    fn scans_fall_on_the_lidars_clock_between_replans() {
        let mut sc = Scenario::load("factory-traffic").expect("built in");
        sc.lidar.beams = 90;
        for (rate, scans, stamps) in
            [(10.0, 11, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]), (3.0, 4, [0.0, 0.0, 1.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0, 1.0])]
        {
            sc.lidar.rate_hz = rate;
            let world = World::new(&sc);
            let mut lidar = LidarSensing::new(&sc, true).expect("valid");
            let mut asked = Vec::new();
            for (i, stamp) in stamps.iter().enumerate() {
                let t = i as f64 * 0.2;
                lidar.scan_until(&world, t, |ts| {
                    asked.push(ts);
                    sc.start
                });
                let (_, _, at) = lidar.obstacles(t);
                assert!((at - stamp).abs() < 1e-9, "{rate} Hz, replan at {t}: stamped {at}");
            }
            let expected: Vec<f64> = (0..scans).map(|k| k as f64 / rate).collect();
            assert_eq!(asked, expected, "{rate} Hz");
            assert_eq!(lidar.report().scans, scans as u64);
        }
    }
}
