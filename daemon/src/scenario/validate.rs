//! Validation of a [`ScenarioFile`] into a [`Scenario`], one function per section of the file.
//! Every error names the field it is about (`ScenarioError::Invalid`); the sections are checked
//! in file order, so the first broken field of the file is the one reported.
//!
//! "Valid" means "the planner can use it": every number has a range ([`ranges`]) that the conic
//! programs and the exact models take without losing precision or tripping an assertion (a
//! power-cone exponent of exactly 1, a bound of zero width, an infinite scale). The ranges are
//! wide (several orders of magnitude beyond any real robot or radio) and documented in
//! `docs/scenario-format.md`; each end is refused with the field named.

use super::file::{
    ChannelSpec, MissionSpec, ModelSpec, ObstacleSpec, PathLossSpec, RegionSpec, RobotSpec, ScenarioFile, SensorSpec,
    TruthSpec,
};
use super::{invalid, Scenario, ScenarioError};
use crate::model::channel::{
    db_to_linear, dbm_to_watts, power_in_range, LinkBudget, PathLoss, Region, Sensor, POWER_RANGE_W,
};
use crate::model::geometry::{separation, ConvexPolygon2, Pose2, Vec2};
use crate::model::kinematics::{ControlLimits, Kinematics};
use crate::model::learning::LearningModel;
use crate::planner::mission::{Mission, Robot};
use crate::planner::scheme::Scheme;
use crate::planner::settings::{PlannerSettings, WeightError, Weights};

/// The range of every number a scenario gives, as `(lowest, highest)`, both ends included. One
/// table, so the documentation and the checks cannot drift apart.
pub mod ranges {
    /// Any coordinate, length or heading of the file, metres or radians: the wire's bound
    /// (`cldnav_schema::capacity::MAX_COORDINATE`), so a scene the daemon loads can be sent back.
    pub const COORDINATE: f64 = cldnav_schema::capacity::MAX_COORDINATE;
    /// Speeds and turn controls (m/s, rad/s or rad), in magnitude.
    pub const CONTROL: f64 = 100.0;
    /// Acceleration and turn-rate limits, per second.
    pub const RATE: (f64, f64) = (1e-3, 1e3);
    /// Cruising speed, m/s (at most the maximum speed as well).
    pub const NOMINAL_SPEED: (f64, f64) = (1e-3, CONTROL);
    /// Ackermann wheelbase, m.
    pub const WHEELBASE: (f64, f64) = (1e-2, 100.0);
    /// Step T0, s.
    pub const STEP_S: (f64, f64) = (1e-3, 10.0);
    /// Distances of the planner (d_min, d_max, fixed distance, margins), m.
    pub const DISTANCE: f64 = 1e3;
    /// MM iteration cap.
    pub const MM_ITERATIONS: usize = 1000;
    /// Relative tolerances of MM (gap, objective).
    pub const TOLERANCE: (f64, f64) = (1e-12, 1e3);
    /// Trust region in position, m.
    pub const TRUST_POSITION_M: (f64, f64) = (1e-6, 1e3);
    /// Trust region in heading, rad.
    pub const TRUST_HEADING_RAD: (f64, f64) = (1e-6, 10.0);
    /// Penalty on clearance slack.
    pub const SLACK_PENALTY: (f64, f64) = (1e-3, 1e9);
    /// Goal tolerance, m.
    pub const GOAL_TOLERANCE: (f64, f64) = (1e-6, DISTANCE);
    /// Noise power, dBm.
    pub const NOISE_DBM: (f64, f64) = (-200.0, 30.0);
    /// Bandwidth, Hz.
    pub const BANDWIDTH_HZ: (f64, f64) = (1.0, 1e10);
    /// Server antennas (array gain).
    pub const ANTENNAS: (f64, f64) = (1.0, 1e4);
    /// Gain at 1 m, dB.
    pub const BETA_DB: (f64, f64) = (-200.0, 30.0);
    /// Path-loss exponent.
    pub const ALPHA: (f64, f64) = (1.0, 10.0);
    /// Learning-curve scale a.
    pub const CURVE_SCALE: (f64, f64) = (1e-6, 1e3);
    /// Learning-curve exponent b: the learning term's power cone has the exponent `1 / (1 + b)`,
    /// which must stay clear of 1 (b rounding away) and of 0.
    pub const CURVE_EXPONENT: (f64, f64) = (1e-3, 10.0);
    /// Historical samples A (at least one: the curve is `a n^-b` from `n = A` on).
    pub const HISTORICAL_SAMPLES: (f64, f64) = (1.0, 1e12);
    /// Bits per sample D.
    pub const BITS_PER_SAMPLE: (f64, f64) = (1.0, 1e12);
}

fn check_range(field: &str, v: f64, (lo, hi): (f64, f64)) -> Result<(), ScenarioError> {
    check_finite(field, &[v])?;
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(invalid(field, format!("must be in [{lo:e}, {hi:e}], got {v:e}")))
    }
}

/// Finite and within `limit` in magnitude (each value).
fn check_magnitude(field: &str, values: &[f64], limit: f64) -> Result<(), ScenarioError> {
    check_finite(field, values)?;
    match values.iter().find(|v| v.abs() > limit) {
        None => Ok(()),
        Some(v) => Err(invalid(field, format!("must be within {limit:e} in magnitude, got {v:e}"))),
    }
}

fn check_finite(field: &str, values: &[f64]) -> Result<(), ScenarioError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(invalid(field, "must be a finite number (not NaN or infinite)"))
    }
}

fn vec2s(field: &str, pts: &[[f64; 2]]) -> Result<Vec<Vec2>, ScenarioError> {
    for (i, p) in pts.iter().enumerate() {
        check_magnitude(&format!("{field}[{i}]"), p, ranges::COORDINATE)?;
    }
    Ok(pts.iter().map(|p| Vec2::new(p[0], p[1])).collect())
}

fn polygon(field: &str, pts: &[[f64; 2]]) -> Result<ConvexPolygon2, ScenarioError> {
    let v = vec2s(field, pts)?;
    ConvexPolygon2::new(&v).map_err(|e| invalid(field, e.to_string()))
}

fn path_loss(field: &str, spec: &PathLossSpec) -> Result<PathLoss, ScenarioError> {
    check_range(&format!("{field}.beta_db"), spec.beta_db, ranges::BETA_DB)?;
    check_finite(&format!("{field}.alpha"), &[spec.alpha])?;
    if !(ranges::ALPHA.0..=ranges::ALPHA.1).contains(&spec.alpha) {
        return Err(invalid(
            format!("{field}.alpha"),
            format!("path-loss exponent must be in [1, 10], got {}", spec.alpha),
        ));
    }
    Ok(PathLoss { beta: db_to_linear(spec.beta_db), alpha: spec.alpha })
}

/// `[robot]`: kinematics, footprint (convex, around the body origin) and control limits.
fn robot(r: &RobotSpec) -> Result<Robot, ScenarioError> {
    let kinematics = match r.kinematics.as_str() {
        "unicycle" => Kinematics::Unicycle,
        "ackermann" => {
            let l = r.wheelbase.ok_or_else(|| invalid("robot.wheelbase", "required for ackermann kinematics"))?;
            check_range("robot.wheelbase", l, ranges::WHEELBASE)?;
            Kinematics::Ackermann { wheelbase: l }
        }
        other => {
            return Err(invalid("robot.kinematics", format!("must be \"unicycle\" or \"ackermann\", got \"{other}\"")))
        }
    };
    let footprint = polygon("robot.footprint", &r.footprint)?;
    if !footprint.contains(Vec2::zeros()) {
        return Err(invalid("robot.footprint", "must contain the body origin (0, 0)"));
    }
    check_magnitude("robot.speed", &r.speed, ranges::CONTROL)?;
    check_magnitude("robot.turn", &r.turn, ranges::CONTROL)?;
    if r.speed[0] > r.speed[1] {
        return Err(invalid("robot.speed", "minimum above maximum"));
    }
    if r.speed[1] <= 0.0 {
        return Err(invalid("robot.speed", "maximum speed must be positive"));
    }
    if r.turn[0] >= r.turn[1] {
        return Err(invalid("robot.turn", "minimum must be below maximum"));
    }
    if matches!(kinematics, Kinematics::Ackermann { .. }) && r.turn.iter().any(|t| t.abs() >= 1.5) {
        return Err(invalid("robot.turn", "steering angles must be within (-1.5, 1.5) rad"));
    }
    check_range("robot.acceleration", r.acceleration, ranges::RATE)?;
    check_range("robot.turn_rate", r.turn_rate, ranges::RATE)?;
    check_range("robot.nominal_speed", r.nominal_speed, ranges::NOMINAL_SPEED)?;
    if r.nominal_speed > r.speed[1] {
        return Err(invalid("robot.nominal_speed", format!("above the maximum speed {}", r.speed[1])));
    }
    Ok(Robot {
        kinematics,
        footprint,
        limits: ControlLimits {
            min: [r.speed[0], r.turn[0]],
            max: [r.speed[1], r.turn[1]],
            rate: [r.acceleration, r.turn_rate],
        },
        nominal_speed: r.nominal_speed,
    })
}

/// `[planner]`: horizon, step, distances, MM iteration cap, tolerances, margins.
fn planner(p: &PlannerSettings) -> Result<(), ScenarioError> {
    if p.horizon == 0 {
        return Err(invalid("planner.horizon", "must be at least 1"));
    }
    if p.horizon > 200 {
        return Err(invalid("planner.horizon", format!("must be at most 200, got {}", p.horizon)));
    }
    check_range("planner.step_s", p.step_s, ranges::STEP_S)?;
    check_range("planner.d_min", p.d_min, (0.0, ranges::DISTANCE))?;
    check_finite("planner.d_max", &[p.d_max])?;
    if p.d_max < p.d_min {
        return Err(invalid("planner.d_max", format!("must be >= d_min ({})", p.d_min)));
    }
    check_range("planner.d_max", p.d_max, (0.0, ranges::DISTANCE))?;
    check_finite("planner.fixed_distance", &[p.fixed_distance])?;
    if p.fixed_distance < p.d_min {
        return Err(invalid("planner.fixed_distance", format!("must be >= d_min ({})", p.d_min)));
    }
    check_range("planner.fixed_distance", p.fixed_distance, (0.0, ranges::DISTANCE))?;
    check_range("planner.pmm_margin", p.pmm_margin, (0.0, ranges::DISTANCE))?;
    if p.max_mm_iterations == 0 {
        return Err(invalid("planner.max_mm_iterations", "must be at least 1"));
    }
    if p.max_mm_iterations > ranges::MM_ITERATIONS {
        return Err(invalid(
            "planner.max_mm_iterations",
            format!("must be at most {}, got {}", ranges::MM_ITERATIONS, p.max_mm_iterations),
        ));
    }
    for (f, v, range) in [
        ("planner.gap_tolerance", p.gap_tolerance, ranges::TOLERANCE),
        ("planner.objective_tolerance", p.objective_tolerance, ranges::TOLERANCE),
        ("planner.trust_position_m", p.trust_position_m, ranges::TRUST_POSITION_M),
        ("planner.trust_heading_rad", p.trust_heading_rad, ranges::TRUST_HEADING_RAD),
        ("planner.slack_penalty", p.slack_penalty, ranges::SLACK_PENALTY),
    ] {
        check_range(f, v, range)?;
    }
    for (f, v) in [("planner.guide_margin", p.guide_margin), ("planner.prune_margin", p.prune_margin)] {
        check_range(f, v, (0.0, ranges::DISTANCE))?;
    }
    Ok(())
}

/// `[weights]`: the one weight check, [`Weights::validate`], with the field named.
fn weights(w: &Weights) -> Result<(), ScenarioError> {
    w.validate().map_err(|e| match e {
        WeightError::OutOfRange { name, .. } => invalid(format!("weights.{name}"), e.to_string()),
        WeightError::Unknown(name) => invalid(format!("weights.{name}"), "unknown weight"),
    })
}

/// `[mission]`: start, goal, tolerance and scheme; returns the scheme and the reference (start,
/// waypoints, goal).
fn mission(mi: &MissionSpec) -> Result<(Scheme, Vec<Vec2>), ScenarioError> {
    check_magnitude("mission.start", &mi.start, ranges::COORDINATE)?;
    check_magnitude("mission.goal", &mi.goal, ranges::COORDINATE)?;
    check_range("mission.goal_tolerance", mi.goal_tolerance, ranges::GOAL_TOLERANCE)?;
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
    check_range("channel.noise_dbm", c.noise_dbm, ranges::NOISE_DBM)?;
    check_range("channel.bandwidth_hz", c.bandwidth_hz, ranges::BANDWIDTH_HZ)?;
    check_range("channel.antennas", c.antennas, ranges::ANTENNAS)?;
    Ok(LinkBudget { noise_w: dbm_to_watts(c.noise_dbm), bandwidth_hz: c.bandwidth_hz, array_gain: c.antennas })
}

/// `[[obstacles]]`: convex polygons and their names (default `obstacle<i>`).
fn obstacles(specs: &[ObstacleSpec]) -> Result<(Vec<ConvexPolygon2>, Vec<String>), ScenarioError> {
    let mut obstacles = Vec::with_capacity(specs.len());
    let mut names = Vec::with_capacity(specs.len());
    for (i, o) in specs.iter().enumerate() {
        obstacles.push(polygon(&format!("obstacles[{i}].vertices"), &o.vertices)?);
        names.push(if o.name.is_empty() { format!("obstacle{i}") } else { o.name.clone() });
    }
    Ok((obstacles, names))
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
        check_range(&format!("{f}.a"), m.a, ranges::CURVE_SCALE)?;
        check_range(&format!("{f}.b"), m.b, ranges::CURVE_EXPONENT)?;
        check_range(&format!("{f}.historical_samples"), m.historical_samples, ranges::HISTORICAL_SAMPLES)?;
        check_range(&format!("{f}.bits_per_sample"), m.bits_per_sample, ranges::BITS_PER_SAMPLE)?;
        models.push(LearningModel {
            name: m.name.clone(),
            a: m.a,
            b: m.b,
            historical_samples: m.historical_samples,
            bits_per_sample: m.bits_per_sample,
        });
    }
    Ok(models)
}

/// `[[sensors]]`: position outside every obstacle, power, the model fed (by name in
/// `[[models]]`), path loss and regions.
fn sensors(
    specs: &[SensorSpec],
    models: &[ModelSpec],
    obstacles: &[ConvexPolygon2],
    names: &[String],
) -> Result<Vec<Sensor>, ScenarioError> {
    let mut sensors = Vec::with_capacity(specs.len());
    for (i, s) in specs.iter().enumerate() {
        let f = format!("sensors[{i}]");
        check_magnitude(&format!("{f}.position"), &s.position, ranges::COORDINATE)?;
        let position = Vec2::new(s.position[0], s.position[1]);
        if let Some((j, name)) =
            obstacles.iter().zip(names).enumerate().find_map(|(j, (o, n))| o.contains(position).then_some((j, n)))
        {
            return Err(invalid(format!("{f}.position"), format!("inside obstacles[{j}] ({name})")));
        }
        if !power_in_range(s.power_w) {
            let (lo, hi) = POWER_RANGE_W;
            return Err(invalid(format!("{f}.power_w"), format!("must be in [{lo:e}, {hi}] W, got {:e}", s.power_w)));
        }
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

/// Checks a planner [`Mission`] that did not come from a scenario file (one read back from a
/// trace, which `trace replay` hands the planner) against the same ranges, with the scenario
/// file's field names. Polygons and regions check themselves when they are decoded.
pub fn check_mission(m: &Mission) -> Result<(), ScenarioError> {
    let r = &m.robot;
    let l = &r.limits;
    check_magnitude("robot.speed", &[l.min[0], l.max[0]], ranges::CONTROL)?;
    check_magnitude("robot.turn", &[l.min[1], l.max[1]], ranges::CONTROL)?;
    if l.min[0] > l.max[0] || l.max[0] <= 0.0 {
        return Err(invalid("robot.speed", "minimum above maximum, or no positive maximum"));
    }
    if l.min[1] >= l.max[1] {
        return Err(invalid("robot.turn", "minimum must be below maximum"));
    }
    check_range("robot.acceleration", l.rate[0], ranges::RATE)?;
    check_range("robot.turn_rate", l.rate[1], ranges::RATE)?;
    check_range("robot.nominal_speed", r.nominal_speed, (ranges::NOMINAL_SPEED.0, l.max[0]))?;
    if let Kinematics::Ackermann { wheelbase } = r.kinematics {
        check_range("robot.wheelbase", wheelbase, ranges::WHEELBASE)?;
        if l.min[1].abs() >= 1.5 || l.max[1].abs() >= 1.5 {
            return Err(invalid("robot.turn", "steering angles must be within (-1.5, 1.5) rad"));
        }
    }
    for (i, v) in r.footprint.vertices().iter().enumerate() {
        check_magnitude(&format!("robot.footprint[{i}]"), &[v.x, v.y], ranges::COORDINATE)?;
    }
    if !r.footprint.contains(Vec2::zeros()) {
        return Err(invalid("robot.footprint", "must contain the body origin (0, 0)"));
    }
    planner(&m.settings)?;
    weights(&m.weights)?;
    if m.reference.len() < 2 {
        return Err(invalid("mission.waypoints", "a reference needs a start and a goal"));
    }
    for (i, p) in m.reference.iter().enumerate() {
        check_magnitude(&format!("mission.reference[{i}]"), &[p.x, p.y], ranges::COORDINATE)?;
    }
    check_range("mission.goal_tolerance", m.goal_tolerance, ranges::GOAL_TOLERANCE)?;
    let watts = |(lo, hi): (f64, f64)| (dbm_to_watts(lo), dbm_to_watts(hi));
    check_range("channel.noise_dbm (as watts)", m.link.noise_w, watts(ranges::NOISE_DBM))?;
    check_range("channel.bandwidth_hz", m.link.bandwidth_hz, ranges::BANDWIDTH_HZ)?;
    check_range("channel.antennas", m.link.array_gain, ranges::ANTENNAS)?;
    for (i, md) in m.models.iter().enumerate() {
        let f = format!("models[{i}]");
        check_range(&format!("{f}.a"), md.a, ranges::CURVE_SCALE)?;
        check_range(&format!("{f}.b"), md.b, ranges::CURVE_EXPONENT)?;
        check_range(&format!("{f}.historical_samples"), md.historical_samples, ranges::HISTORICAL_SAMPLES)?;
        check_range(&format!("{f}.bits_per_sample"), md.bits_per_sample, ranges::BITS_PER_SAMPLE)?;
    }
    let gain = |(lo, hi): (f64, f64)| (db_to_linear(lo), db_to_linear(hi));
    let loss = |f: &str, pl: &PathLoss| {
        check_range(&format!("{f}.beta_db (as a gain)"), pl.beta, gain(ranges::BETA_DB))?;
        check_range(&format!("{f}.alpha"), pl.alpha, ranges::ALPHA)
    };
    for (i, sn) in m.sensors.iter().enumerate() {
        let f = format!("sensors[{i}]");
        check_magnitude(&format!("{f}.position"), &[sn.position.x, sn.position.y], ranges::COORDINATE)?;
        if !power_in_range(sn.power_w) {
            let (lo, hi) = POWER_RANGE_W;
            return Err(invalid(format!("{f}.power_w"), format!("must be in [{lo:e}, {hi}] W, got {:e}", sn.power_w)));
        }
        if sn.model >= m.models.len() {
            return Err(invalid(
                format!("{f}.model"),
                format!("model index {} but {} models", sn.model, m.models.len()),
            ));
        }
        loss(&format!("{f}.loss"), &sn.default_loss)?;
        for (j, rg) in sn.regions.iter().enumerate() {
            loss(&format!("{f}.regions[{j}].loss"), &rg.loss)?;
        }
    }
    Ok(())
}

impl ScenarioFile {
    /// Validates every section, in file order, and builds the scenario.
    pub fn validate(&self) -> Result<Scenario, ScenarioError> {
        let robot = robot(&self.robot)?;
        planner(&self.planner)?;
        weights(&self.weights)?;
        let (scheme, reference) = mission(&self.mission)?;
        let link = channel(&self.channel)?;
        let (obstacles, obstacle_names) = obstacles(&self.obstacles)?;
        placement(&robot, &self.mission, &obstacles, &obstacle_names)?;
        let models = models(&self.models)?;
        let sensors = sensors(&self.sensors, &self.models, &obstacles, &obstacle_names)?;
        let truth_sensors = truth(&self.truth, &sensors)?;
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
        };
        Ok(Scenario { mission, start: self.mission.start, obstacles, obstacle_names, truth_sensors })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::BUILT_IN;

    fn factory() -> ScenarioFile {
        let (_, text) = BUILT_IN.iter().find(|(n, _)| *n == "factory").expect("built in");
        ScenarioFile::parse(text).expect("factory parses")
    }

    /// Validates `file` and returns the field of the error, with its message.
    fn refused(file: &ScenarioFile) -> (String, String) {
        match file.validate() {
            Ok(_) => panic!("must be refused"),
            Err(ScenarioError::Invalid { field, message }) => (field, message),
            Err(e) => panic!("not a field error: {e}"),
        }
    }

    #[test]
    fn the_built_in_scenes_are_valid() {
        for (name, text) in BUILT_IN {
            let sc = ScenarioFile::parse(text).and_then(|f| f.validate());
            assert!(sc.is_ok(), "{name}: {:?}", sc.err());
        }
    }

    #[test]
    fn robot_section() {
        let mut f = factory();
        f.robot.kinematics = "tank".into();
        let (field, message) = refused(&f);
        assert_eq!(field, "robot.kinematics");
        assert!(message.contains("tank"), "{message}");
        let mut f = factory();
        f.robot.footprint = vec![[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]];
        assert_eq!(refused(&f).0, "robot.footprint");
        let mut f = factory();
        f.robot.nominal_speed = 2.0;
        assert_eq!(refused(&f).0, "robot.nominal_speed");
    }

    #[test]
    fn planner_section() {
        let mut f = factory();
        f.planner.horizon = 0;
        assert_eq!(refused(&f).0, "planner.horizon");
        let mut f = factory();
        f.planner.d_max = 0.01;
        assert_eq!(refused(&f).0, "planner.d_max");
        let mut f = factory();
        f.planner.trust_heading_rad = f64::NAN;
        assert_eq!(refused(&f).0, "planner.trust_heading_rad");
    }

    #[test]
    fn weights_section() {
        let mut f = factory();
        f.weights.learning = -1.0;
        let (field, message) = refused(&f);
        assert_eq!(field, "weights.learning");
        assert!(message.contains("-1"), "{message}");
    }

    #[test]
    fn mission_section() {
        let mut f = factory();
        f.mission.scheme = "fastest".into();
        assert_eq!(refused(&f).0, "mission.scheme");
        let mut f = factory();
        f.mission.goal = [f.mission.start[0], f.mission.start[1]];
        assert_eq!(refused(&f).0, "mission.goal");
        let mut f = factory();
        f.mission.waypoints = vec![[3.0, f64::INFINITY]];
        assert_eq!(refused(&f).0, "mission.waypoints[0]");
        let mut f = factory();
        f.mission.start = [4.0, 5.2, 0.0];
        let (field, message) = refused(&f);
        assert_eq!(field, "mission.start");
        assert!(message.contains("crate"), "{message}");
    }

    #[test]
    fn channel_section() {
        let mut f = factory();
        f.channel.bandwidth_hz = 0.0;
        assert_eq!(refused(&f).0, "channel.bandwidth_hz");
    }

    #[test]
    fn obstacles_section() {
        let mut f = factory();
        f.obstacles[2].vertices = vec![[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]];
        assert_eq!(refused(&f).0, "obstacles[2].vertices");
    }

    #[test]
    fn models_section() {
        let mut f = factory();
        f.models[1].name = f.models[0].name.clone();
        let (field, message) = refused(&f);
        assert_eq!(field, "models[1].name");
        assert!(message.contains("duplicate"), "{message}");
        let mut f = factory();
        f.models[0].b = 0.0;
        assert_eq!(refused(&f).0, "models[0].b");
    }

    #[test]
    fn sensors_section() {
        let mut f = factory();
        f.sensors[0].model = "gpt".into();
        assert_eq!(refused(&f).0, "sensors[0].model");
        let mut f = factory();
        f.sensors[1].loss.alpha = 11.0;
        assert_eq!(refused(&f).0, "sensors[1].loss.alpha");
        let mut f = factory();
        f.sensors[0].position = [4.0, 5.2];
        assert_eq!(refused(&f).0, "sensors[0].position");
    }

    #[test]
    fn regions_of_a_sensor() {
        let mut f = factory();
        f.sensors[1].regions[0].vertices.truncate(2);
        let (field, message) = refused(&f);
        assert_eq!(field, "sensors[1].regions[0].vertices");
        assert!(message.contains("3 vertices"), "{message}");
    }

    #[test]
    fn truth_section() {
        let mut f = factory();
        f.truth.sensors.push(super::super::file::TruthSensorSpec { name: "s7".into(), loss: None, regions: None });
        let (field, message) = refused(&f);
        assert_eq!(field, "truth.sensors[0].name");
        assert!(message.contains("s7"), "{message}");
    }

    /// Finding 3 (issue 13): `b = 5e-324` passed "positive" and panicked in the program builder
    /// (the power cone's exponent `1 / (1 + b)` rounds to 1). Every number the planner uses has a
    /// range it can take; each end is refused with the field named.
    #[test]
    fn models_within_what_the_solver_takes() {
        for (set, field) in [
            (&(|m: &mut ModelSpec| m.b = 5e-324) as &dyn Fn(&mut ModelSpec), "models[0].b"),
            (&|m: &mut ModelSpec| m.b = 1e-17, "models[0].b"),
            (&|m: &mut ModelSpec| m.b = 1e300, "models[0].b"),
            (&|m: &mut ModelSpec| m.a = 5e-324, "models[0].a"),
            (&|m: &mut ModelSpec| m.a = 1e300, "models[0].a"),
            (&|m: &mut ModelSpec| m.historical_samples = 1e-300, "models[0].historical_samples"),
            (&|m: &mut ModelSpec| m.historical_samples = 1e300, "models[0].historical_samples"),
            (&|m: &mut ModelSpec| m.bits_per_sample = 5e-324, "models[0].bits_per_sample"),
            (&|m: &mut ModelSpec| m.bits_per_sample = 1e300, "models[0].bits_per_sample"),
        ] {
            let mut f = factory();
            set(&mut f.models[0]);
            let (got, message) = refused(&f);
            assert_eq!(got, field, "{message}");
            assert!(message.contains("must be in"), "{message}");
        }
    }

    #[test]
    fn sensors_within_what_the_solver_takes() {
        let mut f = factory();
        f.sensors[0].power_w = 5e-324;
        let (field, message) = refused(&f);
        assert_eq!(field, "sensors[0].power_w");
        assert!(message.contains("1e-6"), "{message}");
        let mut f = factory();
        f.sensors[1].power_w = 1e3;
        assert_eq!(refused(&f).0, "sensors[1].power_w");
        let mut f = factory();
        f.sensors[0].loss.beta_db = 1e300;
        assert_eq!(refused(&f).0, "sensors[0].loss.beta_db");
        let mut f = factory();
        f.sensors[1].regions[0].loss.beta_db = -1e300;
        assert_eq!(refused(&f).0, "sensors[1].regions[0].loss.beta_db");
        let mut f = factory();
        f.sensors[0].position = [1e7, 0.0];
        assert_eq!(refused(&f).0, "sensors[0].position");
    }

    #[test]
    fn channel_within_what_the_solver_takes() {
        for (set, field) in [
            (&(|c: &mut ChannelSpec| c.bandwidth_hz = 5e-324) as &dyn Fn(&mut ChannelSpec), "channel.bandwidth_hz"),
            (&|c: &mut ChannelSpec| c.bandwidth_hz = 1e300, "channel.bandwidth_hz"),
            (&|c: &mut ChannelSpec| c.antennas = 1e-300, "channel.antennas"),
            (&|c: &mut ChannelSpec| c.antennas = 1e300, "channel.antennas"),
            (&|c: &mut ChannelSpec| c.noise_dbm = -1e300, "channel.noise_dbm"),
            (&|c: &mut ChannelSpec| c.noise_dbm = 1e300, "channel.noise_dbm"),
        ] {
            let mut f = factory();
            set(&mut f.channel);
            assert_eq!(refused(&f).0, field);
        }
    }

    #[test]
    fn robot_and_planner_within_what_the_solver_takes() {
        let mut f = factory();
        f.robot.acceleration = 5e-324;
        assert_eq!(refused(&f).0, "robot.acceleration");
        let mut f = factory();
        f.robot.turn_rate = 1e300;
        assert_eq!(refused(&f).0, "robot.turn_rate");
        let mut f = factory();
        f.robot.speed = [-1e300, 1.0];
        assert_eq!(refused(&f).0, "robot.speed");
        let mut f = factory();
        f.robot.turn = [-1e300, 1e300];
        assert_eq!(refused(&f).0, "robot.turn");
        let mut f = factory();
        f.robot.nominal_speed = 5e-324;
        assert_eq!(refused(&f).0, "robot.nominal_speed");
        let mut f = factory();
        f.robot.footprint = vec![[-1e300, -1.0], [1e300, -1.0], [1e300, 1.0], [-1e300, 1.0]];
        assert_eq!(refused(&f).0, "robot.footprint[0]");
        let mut f = factory();
        f.planner.step_s = 5e-324;
        assert_eq!(refused(&f).0, "planner.step_s");
        let mut f = factory();
        f.planner.step_s = 1e300;
        assert_eq!(refused(&f).0, "planner.step_s");
        let mut f = factory();
        f.planner.max_mm_iterations = usize::MAX;
        assert_eq!(refused(&f).0, "planner.max_mm_iterations");
        let mut f = factory();
        f.planner.slack_penalty = 1e300;
        assert_eq!(refused(&f).0, "planner.slack_penalty");
        let mut f = factory();
        f.planner.trust_position_m = 5e-324;
        assert_eq!(refused(&f).0, "planner.trust_position_m");
        let mut f = factory();
        f.planner.d_max = 1e300;
        assert_eq!(refused(&f).0, "planner.d_max");
        let mut f = factory();
        f.mission.goal_tolerance = 1e300;
        assert_eq!(refused(&f).0, "mission.goal_tolerance");
        let mut f = factory();
        f.mission.start = [1.0, 5.0, 1e300];
        assert_eq!(refused(&f).0, "mission.start");
        let mut f = factory();
        f.obstacles[0].vertices[0] = [-1e300, 4.7];
        assert_eq!(refused(&f).0, "obstacles[0].vertices[0]");
    }

    /// Finding 9 (issue 13): a waypoint inside an obstacle was accepted.
    #[test]
    fn a_waypoint_inside_an_obstacle_is_refused() {
        let mut f = factory();
        f.mission.waypoints = vec![[2.0, 5.0], [4.0, 5.2]];
        let (field, message) = refused(&f);
        assert_eq!(field, "mission.waypoints[1]");
        assert!(message.contains("crate"), "{message}");
    }

    /// A mission read back from a trace is held to the same ranges (`trace replay`).
    #[test]
    fn missions_from_elsewhere_are_checked_alike() {
        let sc = factory().validate().expect("factory");
        assert!(check_mission(&sc.mission).is_ok());
        let mut m = sc.mission.clone();
        m.models[1].b = 5e-324;
        assert!(matches!(check_mission(&m), Err(ScenarioError::Invalid { field, .. }) if field == "models[1].b"));
        let mut m = sc.mission.clone();
        m.sensors[0].model = 7;
        assert!(matches!(check_mission(&m), Err(ScenarioError::Invalid { field, .. }) if field == "sensors[0].model"));
        let mut m = sc.mission.clone();
        m.link.noise_w = 0.0;
        assert!(check_mission(&m).is_err());
        let mut m = sc.mission;
        m.weights.rate = f64::NAN;
        assert!(matches!(check_mission(&m), Err(ScenarioError::Invalid { field, .. }) if field == "weights.rate"));
    }
}
