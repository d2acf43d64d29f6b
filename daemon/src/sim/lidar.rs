//! A simulated 2D lidar, and the closed loop's obstacles taken from it through the perception
//! crate instead of from the truth (`sim --perception lidar`).
//!
//! Each replan, the lidar (mounted on the robot, [`LidarSpec`]) casts its beams against every
//! obstacle where the world has it at that moment, movers included; the nearest hit is the
//! beam's range, occlusion included, with Gaussian range noise; no hit within the maximum range
//! is no return. The scan goes through `cldnav_perception` with the scenario's static obstacles
//! as its known map. The planner gets the map (a robot has one) and what perception made of the
//! rest: polygons and estimated motions. Unmapped ([`LidarSpec::mapped`] false), it gets only
//! what perception made of the scan. No true mover shape and no true velocity reaches it.
//! The world's collision check stays against the truth. One scan per replan: the tracker runs
//! at the replan rate (5 Hz at `step_s` 0.2).

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::{Ray, RayCast};
use rand::rngs::Xoshiro256PlusPlus;
use rand::SeedableRng;

use super::world::{standard_normal, World};
use crate::model::geometry::{ConvexPolygon2, Vec2};
use crate::model::kinematics::State;
use crate::model::motion::ObstacleMotion;
use crate::scenario::Scenario;
use cldnav_perception::{Perception, PerceptionSettings, Scan, SensorPose, StaticMap};

/// The simulated lidar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarSpec {
    /// Beams per scan (default 720).
    pub beams: usize,
    /// Field of view, centred on the sensor's x axis, radians (default a full turn).
    pub fov_rad: f64,
    /// Longest range, metres (default 30).
    pub max_range_m: f64,
    /// Range noise (one sigma), metres (default 0.01).
    pub range_sigma_m: f64,
    /// The sensor's pose in the robot's frame `(x, y, theta)` (default the robot's origin).
    pub mounting: [f64; 3],
    /// Whether the scenario's static obstacles are the robot's known map (default true). Without
    /// it the planner gets only what perception makes of the scan, walls and racks included.
    pub mapped: bool,
}

impl Default for LidarSpec {
    fn default() -> Self {
        Self {
            beams: 720,
            fov_rad: std::f64::consts::TAU,
            max_range_m: 30.0,
            range_sigma_m: 0.01,
            mounting: [0.0; 3],
            mapped: true,
        }
    }
}

/// What the planner is told of the obstacles, from the lidar.
pub struct LidarSensing {
    spec: LidarSpec,
    perception: Perception,
    map: Vec<ConvexPolygon2>,
    rng: Xoshiro256PlusPlus,
    /// Pieces perception made that the planner's polygon check refused (counted, not planned).
    pub refused: usize,
}

impl LidarSensing {
    /// The lidar of `spec` on the scenario's robot, the scenario's static obstacles its map;
    /// refused when the range noise is not a valid perception setting.
    pub fn new(scenario: &Scenario, spec: LidarSpec) -> Result<Self, cldnav_perception::SettingsError> {
        let map: Vec<ConvexPolygon2> = scenario
            .obstacles
            .iter()
            .zip(&scenario.movers)
            .filter(|(_, m)| spec.mapped && m.is_none())
            .map(|(o, _)| o.clone())
            .collect();
        let raw: Vec<Vec<[f64; 2]>> = map.iter().map(|o| o.vertices().iter().map(|v| [v.x, v.y]).collect()).collect();
        // The scenario's polygons passed the same check when the scenario was loaded.
        let known = StaticMap::new(&raw).unwrap_or_default();
        let settings =
            PerceptionSettings { range_sigma: spec.range_sigma_m.max(1e-4), ..PerceptionSettings::default() };
        let perception = Perception::new(settings)?.with_map(known);
        Ok(Self { spec, perception, map, rng: Xoshiro256PlusPlus::seed_from_u64(scenario.seed), refused: 0 })
    }

    /// The obstacles and motions for a replan at time `t` with the robot at `pose`: the map,
    /// then what perception made of a scan taken there and then.
    pub fn sense(&mut self, world: &World<'_>, t: f64, pose: State) -> (Vec<ConvexPolygon2>, Vec<ObstacleMotion>) {
        let sensor = self.sensor_pose(pose);
        let ranges = self.cast(world, t, sensor);
        let step = self.spec.fov_rad / self.spec.beams as f64;
        let scan = Scan {
            ranges: &ranges,
            angle_min: -0.5 * self.spec.fov_rad,
            angle_increment: step,
            range_min: 0.0,
            range_max: self.spec.max_range_m,
            stamp_s: t,
        };
        let mut obstacles = self.map.clone();
        let mut motions = vec![ObstacleMotion::STATIC; obstacles.len()];
        let Ok(seen) = self.perception.process(&scan, sensor) else { return (obstacles, motions) };
        for (p, m) in seen.polygons.iter().zip(&seen.motions) {
            let vertices: Vec<Vec2> = p.iter().map(|v| Vec2::new(v[0], v[1])).collect();
            match ConvexPolygon2::new(&vertices) {
                Ok(poly) => {
                    obstacles.push(poly);
                    motions.push(ObstacleMotion {
                        velocity: Vec2::new(m.vx, m.vy),
                        yaw_rate: m.yaw_rate,
                        growth: m.growth,
                    });
                }
                Err(_) => self.refused += 1,
            }
        }
        (obstacles, motions)
    }

    fn sensor_pose(&self, pose: State) -> SensorPose {
        let [mx, my, mt] = self.spec.mounting;
        let (s, c) = pose[2].sin_cos();
        SensorPose { x: pose[0] + c * mx - s * my, y: pose[1] + s * mx + c * my, theta: pose[2] + mt }
    }

    /// The ranges of one scan from `sensor` against the world at `t` (infinite: no return).
    fn cast(&mut self, world: &World<'_>, t: f64, sensor: SensorPose) -> Vec<f64> {
        let shapes = world.obstacles_at(t);
        let identity = Pose::new(Vector::ZERO, 0.0);
        let origin = Vector::new(sensor.x, sensor.y);
        let step = self.spec.fov_rad / self.spec.beams as f64;
        (0..self.spec.beams)
            .map(|i| {
                let a = sensor.theta - 0.5 * self.spec.fov_rad + i as f64 * step;
                let ray = Ray::new(origin, Vector::new(a.cos(), a.sin()));
                let hit = shapes
                    .iter()
                    .filter_map(|o| o.shape().cast_ray(&identity, &ray, self.spec.max_range_m, true))
                    .fold(f64::INFINITY, f64::min);
                if hit.is_finite() {
                    (hit + self.spec.range_sigma_m * standard_normal(&mut self.rng)).max(0.0)
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }
}
