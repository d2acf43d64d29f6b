//! Validation of a [`ScenarioFile`] into a [`Scenario`], one function per section of the file.
//! Every error names the field it is about (`ScenarioError::Invalid`); the sections are checked
//! in file order, so the first broken field of the file is the one reported.
//!
//! "Valid" means "the planner can use it": the ranges and the checks of the domain types are the
//! planner's ([`limits`], [`Robot::validate`], `PlannerSettings::validate`, the
//! `planner::mission` checks); this file keeps what only the file knows (its units, dBm and dB,
//! its names and cross-references, the polygons as vertex lists, where things stand against the
//! obstacles) and calls those checks section by section. The ranges are documented in
//! `docs/scenario-format.md`; each end is refused with the field named.

use super::file::{
    ChannelSpec, LaneSpec, MissionSpec, ModelSpec, ObstacleSpec, PathLossSpec, RegionSpec, RobotSpec, ScenarioFile,
    SensorSpec, TruthSpec,
};
use super::mover::Mover;
use super::validate_motion::mover;
use super::{invalid, Scenario, ScenarioError};
use crate::model::channel::{db_to_linear, dbm_to_watts, LinkBudget, PathLoss, Region, Sensor};
use crate::model::geometry::{separation, ConvexPolygon2, Pose2, Vec2};
use crate::model::kinematics::{ControlLimits, Kinematics};
use crate::model::lanes::Lane;
use crate::model::learning::LearningModel;
use crate::planner::limits::{self, check_magnitude, check_range};
use crate::planner::mission::{self as domain, Mission, Robot};
use crate::planner::scheme::Scheme;

fn vec2s(field: &str, pts: &[[f64; 2]]) -> Result<Vec<Vec2>, ScenarioError> {
    for (i, p) in pts.iter().enumerate() {
        check_magnitude(&format!("{field}[{i}]"), p, limits::COORDINATE)?;
    }
    Ok(pts.iter().map(|p| Vec2::new(p[0], p[1])).collect())
}

fn polygon(field: &str, pts: &[[f64; 2]]) -> Result<ConvexPolygon2, ScenarioError> {
    let v = vec2s(field, pts)?;
    ConvexPolygon2::new(&v).map_err(|e| invalid(field, e.to_string()))
}

fn path_loss(field: &str, spec: &PathLossSpec) -> Result<PathLoss, ScenarioError> {
    check_range(&format!("{field}.beta_db"), spec.beta_db, limits::BETA_DB)?;
    let loss = PathLoss { beta: db_to_linear(spec.beta_db), alpha: spec.alpha };
    domain::validate_path_loss(field, &loss)?;
    Ok(loss)
}

/// `[robot]`: kinematics and footprint as the file names them, then [`Robot::validate`].
fn robot(r: &RobotSpec) -> Result<Robot, ScenarioError> {
    let kinematics = match r.kinematics.as_str() {
        "unicycle" => Kinematics::Unicycle,
        "ackermann" => {
            let l = r.wheelbase.ok_or_else(|| invalid("robot.wheelbase", "required for ackermann kinematics"))?;
            check_range("robot.wheelbase", l, limits::WHEELBASE)?;
            Kinematics::Ackermann { wheelbase: l }
        }
        other => {
            return Err(invalid("robot.kinematics", format!("must be \"unicycle\" or \"ackermann\", got \"{other}\"")))
        }
    };
    let robot = Robot {
        kinematics,
        footprint: polygon("robot.footprint", &r.footprint)?,
        limits: ControlLimits {
            min: [r.speed[0], r.turn[0]],
            max: [r.speed[1], r.turn[1]],
            rate: [r.acceleration, r.turn_rate],
        },
        nominal_speed: r.nominal_speed,
    };
    robot.validate()?;
    Ok(robot)
}

/// `[mission]`: start, goal, tolerance and scheme; returns the scheme and the reference (start,
/// waypoints, goal).
fn mission(mi: &MissionSpec) -> Result<(Scheme, Vec<Vec2>), ScenarioError> {
    check_magnitude("mission.start", &mi.start, limits::COORDINATE)?;
    check_magnitude("mission.goal", &mi.goal, limits::COORDINATE)?;
    check_range("mission.goal_tolerance", mi.goal_tolerance, limits::GOAL_TOLERANCE)?;
    let scheme = Scheme::parse(&mi.scheme).ok_or_else(|| {
        invalid("mission.scheme", format!("unknown scheme \"{}\" (pmm-commu, obca, rda, rda-commu, cld)", mi.scheme))
    })?;
    let mut reference = vec![Vec2::new(mi.start[0], mi.start[1])];
    reference.extend(vec2s("mission.waypoints", &mi.waypoints)?);
    reference.push(Vec2::new(mi.goal[0], mi.goal[1]));
    if (reference[0] - reference[reference.len() - 1]).norm() < 1e-9 && reference.len() == 2 {
        return Err(invalid("mission.goal", "goal equals the start"));
    }
    Ok((scheme, reference))
}

/// `[channel]`: the link budget.
fn channel(c: &ChannelSpec) -> Result<LinkBudget, ScenarioError> {
    check_range("channel.noise_dbm", c.noise_dbm, limits::NOISE_DBM)?;
    let link = LinkBudget { noise_w: dbm_to_watts(c.noise_dbm), bandwidth_hz: c.bandwidth_hz, array_gain: c.antennas };
    domain::validate_link(&link)?;
    Ok(link)
}

/// The obstacles of a scenario: time-0 shapes, names, and the movers among them.
type Obstacles = (Vec<ConvexPolygon2>, Vec<String>, Vec<Option<Mover>>);

/// `[[obstacles]]`: convex polygons, their names (default `obstacle<i>`) and motions.
fn obstacles(specs: &[ObstacleSpec]) -> Result<Obstacles, ScenarioError> {
    limits::check_count("obstacles", specs.len(), (0, limits::SCENARIO_OBSTACLES))?;
    let mut obstacles = Vec::with_capacity(specs.len());
    let mut names = Vec::with_capacity(specs.len());
    let mut movers = Vec::with_capacity(specs.len());
    for (i, o) in specs.iter().enumerate() {
        let shape = polygon(&format!("obstacles[{i}].vertices"), &o.vertices)?;
        movers.push(o.motion.as_ref().map(|m| mover(&format!("obstacles[{i}].motion"), m, &shape)).transpose()?);
        obstacles.push(shape);
        names.push(if o.name.is_empty() { format!("obstacle{i}") } else { o.name.clone() });
    }
    Ok((obstacles, names, movers))
}

/// The mission against the obstacles: the footprint at the start is clear of every obstacle, and
/// the goal and every waypoint are inside none (the reference would lead into an obstacle).
fn placement(
    robot: &Robot,
    mi: &MissionSpec,
    obstacles: &[ConvexPolygon2],
    names: &[String],
) -> Result<(), ScenarioError> {
    let start_pose = Pose2::new(mi.start[0], mi.start[1], mi.start[2]);
    for (i, (o, name)) in obstacles.iter().zip(names).enumerate() {
        let d = separation(&robot.footprint, start_pose, o).distance;
        if d <= 0.0 {
            return Err(invalid(
                "mission.start",
                format!("robot footprint at the start collides with obstacles[{i}] ({name})"),
            ));
        }
    }
    let goal = Vec2::new(mi.goal[0], mi.goal[1]);
    if let Some((i, name)) =
        obstacles.iter().zip(names).enumerate().find_map(|(i, (o, n))| o.contains(goal).then_some((i, n)))
    {
        return Err(invalid("mission.goal", format!("inside obstacles[{i}] ({name})")));
    }
    for (w, p) in mi.waypoints.iter().enumerate() {
        let p = Vec2::new(p[0], p[1]);
        if let Some((i, name)) =
            obstacles.iter().zip(names).enumerate().find_map(|(i, (o, n))| o.contains(p).then_some((i, n)))
        {
            return Err(invalid(format!("mission.waypoints[{w}]"), format!("inside obstacles[{i}] ({name})")));
        }
    }
    Ok(())
}

/// `[[models]]`: unique names, curve parameters and sample sizes in their ranges.
fn models(specs: &[ModelSpec]) -> Result<Vec<LearningModel>, ScenarioError> {
    let mut models = Vec::with_capacity(specs.len());
    for (i, m) in specs.iter().enumerate() {
        let f = format!("models[{i}]");
        if specs[..i].iter().any(|p| p.name == m.name) {
            return Err(invalid(format!("{f}.name"), format!("duplicate model name \"{}\"", m.name)));
        }
        let model = LearningModel {
            name: m.name.clone(),
            a: m.a,
            b: m.b,
            historical_samples: m.historical_samples,
            bits_per_sample: m.bits_per_sample,
        };
        domain::validate_model(&f, &model)?;
        models.push(model);
    }
    Ok(models)
}

/// `[[sensors]]`: position outside every obstacle, power, the model fed (by name in
/// `[[models]]`), path loss and regions.
///
/// Only a static obstacle may not contain a sensor: a mover that stands over one at time 0 is
/// no different from one that passes over it later (floor sensors; issue 28).
fn sensors(
    specs: &[SensorSpec],
    models: &[ModelSpec],
    obstacles: &[ConvexPolygon2],
    names: &[String],
    movers: &[Option<Mover>],
) -> Result<Vec<Sensor>, ScenarioError> {
    let mut sensors = Vec::with_capacity(specs.len());
    for (i, s) in specs.iter().enumerate() {
        let f = format!("sensors[{i}]");
        check_magnitude(&format!("{f}.position"), &s.position, limits::COORDINATE)?;
        let position = Vec2::new(s.position[0], s.position[1]);
        let standing = |j: usize| movers.get(j).is_none_or(Option::is_none);
        if let Some((j, name)) = obstacles
            .iter()
            .zip(names)
            .enumerate()
            .find_map(|(j, (o, n))| (standing(j) && o.contains(position)).then_some((j, n)))
        {
            return Err(invalid(format!("{f}.position"), format!("inside obstacles[{j}] ({name})")));
        }
        domain::validate_power(&format!("{f}.power_w"), s.power_w)?;
        let model = models
            .iter()
            .position(|m| m.name == s.model)
            .ok_or_else(|| invalid(format!("{f}.model"), format!("no model named \"{}\" in [[models]]", s.model)))?;
        let default_loss = path_loss(&format!("{f}.loss"), &s.loss)?;
        let regions = regions(&format!("{f}.regions"), &s.regions)?;
        sensors.push(Sensor { name: s.name.clone(), position, power_w: s.power_w, model, default_loss, regions });
    }
    Ok(sensors)
}

/// `[truth]`: the planner's sensors with the overrides applied (each names a sensor once and
/// overrides its loss, its regions or both).
fn truth(spec: &TruthSpec, sensors: &[Sensor]) -> Result<Vec<Sensor>, ScenarioError> {
    let mut truth = sensors.to_vec();
    for (i, t) in spec.sensors.iter().enumerate() {
        let f = format!("truth.sensors[{i}]");
        let k = sensors
            .iter()
            .position(|s| s.name == t.name)
            .ok_or_else(|| invalid(format!("{f}.name"), format!("no sensor named \"{}\" in [[sensors]]", t.name)))?;
        if spec.sensors[..i].iter().any(|p| p.name == t.name) {
            return Err(invalid(format!("{f}.name"), format!("sensor \"{}\" overridden twice", t.name)));
        }
        if t.loss.is_none() && t.regions.is_none() {
            return Err(invalid(f, "gives neither loss nor regions: nothing to override"));
        }
        if let Some(loss) = &t.loss {
            truth[k].default_loss = path_loss(&format!("{f}.loss"), loss)?;
        }
        if let Some(specs) = &t.regions {
            truth[k].regions = regions(&format!("{f}.regions"), specs)?;
        }
    }
    Ok(truth)
}

/// A sensor's regions (`[[sensors.regions]]` or a truth override's); `field` is the dotted path
/// of the list.
fn regions(field: &str, specs: &[RegionSpec]) -> Result<Vec<Region>, ScenarioError> {
    let mut regions = Vec::with_capacity(specs.len());
    for (j, r) in specs.iter().enumerate() {
        let rf = format!("{field}[{j}]");
        let vertices = vec2s(&format!("{rf}.vertices"), &r.vertices)?;
        if vertices.len() < 3 {
            return Err(invalid(format!("{rf}.vertices"), "a region needs at least 3 vertices"));
        }
        let name = if r.name.is_empty() { format!("region{j}") } else { r.name.clone() };
        let loss = path_loss(&format!("{rf}.loss"), &r.loss)?;
        regions.push(
            Region::new(name, vertices, loss, r.los).map_err(|e| invalid(format!("{rf}.vertices"), e.to_string()))?,
        );
    }
    Ok(regions)
}

/// The lanes (`[[lanes]]`), checked by [`domain::validate_lanes`].
fn lanes(specs: &[LaneSpec]) -> Result<Vec<Lane>, ScenarioError> {
    let mut lanes = Vec::with_capacity(specs.len());
    for (i, spec) in specs.iter().enumerate() {
        let name = if spec.name.is_empty() { format!("lane{i}") } else { spec.name.clone() };
        lanes.push(Lane { name, path: vec2s(&format!("lanes[{i}].path"), &spec.path)? });
    }
    domain::validate_lanes(&lanes)?;
    Ok(lanes)
}

impl ScenarioFile {
    /// Validates every section, in file order, and builds the scenario.
    pub fn validate(&self) -> Result<Scenario, ScenarioError> {
        let robot = robot(&self.robot)?;
        let lidar = self.robot.lidar.validate()?;
        self.planner.validate()?;
        self.weights.validate().map_err(limits::LimitError::from)?;
        let (scheme, reference) = mission(&self.mission)?;
        let link = channel(&self.channel)?;
        let (obstacles, obstacle_names, movers) = obstacles(&self.obstacles)?;
        placement(&robot, &self.mission, &obstacles, &obstacle_names)?;
        let models = models(&self.models)?;
        let sensors = sensors(&self.sensors, &self.models, &obstacles, &obstacle_names, &movers)?;
        let truth_sensors = truth(&self.truth, &sensors)?;
        let lanes = lanes(&self.lanes)?;
        let mission = Mission {
            name: self.name.clone(),
            robot,
            settings: self.planner.clone(),
            scheme,
            weights: self.weights,
            reference,
            goal_tolerance: self.mission.goal_tolerance,
            link,
            sensors,
            models,
            lanes,
        };
        Ok(Scenario {
            mission,
            start: self.mission.start,
            obstacles,
            obstacle_names,
            movers,
            seed: self.seed,
            truth_sensors,
            lidar,
        })
    }
}

#[cfg(test)]
#[path = "validate_tests.rs"]
mod tests;
