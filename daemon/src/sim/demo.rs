//! The simulated robot of `cldnav demo`: a separate process from the daemon, talking to it only
//! through the client crate (shared memory). It publishes the scene's obstacles (in a scene with
//! movers, every tick where they are then, with their velocities) and its state, drives with
//! the plans it receives in the simulated `World` (`sim/world.rs`: exact robot model, data
//! credited on the scenario's true channel, exact clearance), and reports latency percentiles.
//!
//! At `rate_hz = 1 / T0` (the paper's 5 Hz) it runs in lockstep: publish the state, wait for the
//! plan that answers it, apply its first control for T0. At a higher rate it publishes a state
//! every `1 / rate_hz` seconds and applies the newest plan's control for the elapsed time; the
//! daemon always plans from the newest state, so states it skipped are counted, not queued.
//!
//! Soak mode (`duration`): the mission is driven in laps (at the goal the robot is put back at
//! the start) until the wall-clock duration has passed; the summary then reports the laps, the
//! resident memory of both processes (VmRSS from `/proc/<pid>/status` at the start, at the end
//! and the largest sample, once a second) and the largest gap between two plans.

use std::time::{Duration, Instant};

use cldnav_client::{Client, ConnectError, PublishError, ReceiveError};
use cldnav_schema::PlanSample;
use serde::Serialize;
use thiserror::Error;

use super::closed_loop::Sensing;
use super::lidar::{LidarReport, LidarSensing};
use super::world::World;
use crate::model::geometry::ConvexPolygon2;
use crate::model::kinematics::{Control, State};
use crate::model::learning::DataLedger;
use crate::model::motion::ObstacleMotion;
use crate::scenario::Scenario;
use crate::stats::Percentiles;

/// How the demo robot runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSettings {
    /// State publications per second (default 1 / T0).
    pub rate_hz: f64,
    /// Run as fast as plans arrive instead of in real time (lockstep mode only).
    pub fast: bool,
    /// Give up after this many robot steps.
    pub max_steps: usize,
    /// How long to wait for a plan before counting it missed.
    pub plan_timeout: Duration,
    /// Poll shared memory for the plan instead of blocking on the plan-ready event (lockstep
    /// mode): no wake-up latency, one core busy while the daemon solves.
    pub spin: bool,
    /// Soak mode: drive laps until this much wall time has passed (`max_steps` still caps).
    pub duration: Option<Duration>,
    /// The daemon's process id, for its memory figures.
    pub daemon_pid: Option<u32>,
    /// Where the obstacles it publishes come from: the truth, or what the perception crate
    /// makes of the scenario's simulated lidar (`sim/lidar.rs`; no true mover shape and no true
    /// velocity is published then, every tick publishes the newest scan's).
    pub sensing: Sensing,
}

/// Why the demo robot could not drive.
#[derive(Debug, Error)]
pub enum DemoError {
    /// The client could not open the daemon's services.
    #[error("cannot connect to the daemon's services on prefix {prefix}")]
    Connect {
        /// The service prefix.
        prefix: String,
        /// The client's error.
        #[source]
        source: ConnectError,
    },
    /// No plan answered a state within the readiness timeout.
    #[error("no daemon answered on prefix {prefix} within {timeout:?}")]
    NoDaemon {
        /// The service prefix.
        prefix: String,
        /// How long the robot waited.
        timeout: Duration,
    },
    /// A state or the obstacles could not be published.
    #[error("cannot publish the {what}")]
    Publish {
        /// `state` or `obstacles`.
        what: &'static str,
        /// The client's error.
        #[source]
        source: PublishError,
    },
    /// Receiving a plan failed.
    #[error("cannot receive a plan")]
    Receive(#[source] ReceiveError),
    /// The perception front refused the scenario's lidar.
    #[error("the scenario's lidar is not one the perception front takes")]
    Perception(#[source] cldnav_perception::SettingsError),
}

fn publish_error(what: &'static str) -> impl FnOnce(PublishError) -> DemoError {
    move |source| DemoError::Publish { what, source }
}

/// Why the demo robot stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DemoEnd {
    /// Reached the goal.
    Goal,
    /// Touched an obstacle (exact check).
    Collision,
    /// Step cap.
    StepCap,
    /// The daemon stopped answering.
    NoPlans,
    /// Soak mode: the duration has passed with the daemon answering and no collision.
    Duration,
}

/// Resident memory of one process, kB (VmRSS): at the start, at the end, the largest sample.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RssKb {
    /// After connecting.
    pub start: u64,
    /// At the end.
    pub end: u64,
    /// Largest sample (once a second).
    pub max: u64,
}

impl RssKb {
    fn sample(&mut self, kb: Option<u64>) {
        if let Some(kb) = kb {
            if self.start == 0 {
                self.start = kb;
            }
            self.end = kb;
            self.max = self.max.max(kb);
        }
    }
}

/// VmRSS of a process in kB (`None` where /proc does not say: another OS, the process gone).
pub fn rss_kb(pid: Option<u32>) -> Option<u64> {
    let path = pid.map_or_else(|| "/proc/self/status".to_string(), |p| format!("/proc/{p}/status"));
    let text = std::fs::read_to_string(path).ok()?;
    let line = text.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// The demo's summary.
#[derive(Debug, Clone, Serialize)]
pub struct DemoSummary {
    /// Why it ended.
    pub end: DemoEnd,
    /// Robot steps driven.
    pub steps: usize,
    /// Simulated time, seconds.
    pub time_s: f64,
    /// Wall time, seconds.
    pub wall_s: f64,
    /// States published.
    pub states_published: u64,
    /// Plans received.
    pub plans_received: u64,
    /// States the daemon skipped because a newer one was waiting (never a backlog).
    pub states_skipped_by_daemon: u64,
    /// Ticks on which no new plan had arrived (high-rate mode) or the wait timed out (lockstep).
    pub ticks_without_new_plan: u64,
    /// Plans by status name.
    pub statuses: std::collections::BTreeMap<String, u64>,
    /// Bits received per sensor (on the scenario's true channel).
    pub data_bits: Vec<(String, f64)>,
    /// Classification error per model after the mission, `a (A + collected)^-b`.
    pub classification_error: Vec<(String, f64)>,
    /// Solve time reported by the daemon, ms: p50, p90, p99, max.
    pub solve_ms: [f64; 4],
    /// State published to answering plan received, ms: p50, p90, p99, max (lockstep mode).
    pub round_trip_ms: [f64; 4],
    /// Round trip minus solve time: the daemon's and the transport's overhead, microseconds:
    /// p50, p90, p99, max (lockstep mode).
    pub overhead_us: [f64; 4],
    /// Of the overhead: state published to taken by the daemon (wake-up), microseconds.
    pub wake_us: [f64; 4],
    /// Of the overhead: the daemon's own processing outside the solve (validation, ledger,
    /// writing and sending the plan), microseconds.
    pub daemon_us: [f64; 4],
    /// Of the overhead: plan sent to received by the robot (its wake-up), microseconds.
    pub delivery_us: [f64; 4],
    /// Smallest exact clearance along the driven path, metres.
    pub min_clearance_m: f64,
    /// Smallest exact clearance to a moving obstacle, between the poses too (the simulator's
    /// continuous check), metres (`null` without movers).
    pub min_clearance_moving_m: f64,
    /// Goals reached (soak mode drives laps; 1 for a normal run that reached its goal).
    pub laps: u64,
    /// Largest wall time between two consecutive new plans, ms (from the first plan on).
    pub max_plan_gap_ms: f64,
    /// The daemon's resident memory (zero where it could not be read).
    pub daemon_rss_kb: RssKb,
    /// The robot's (this process's) resident memory.
    pub robot_rss_kb: RssKb,
    /// What the lidar's scans came to (`--perception lidar` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lidar: Option<LidarReport>,
}

impl DemoSummary {
    /// A summary before the first step: nothing counted, no percentiles.
    fn empty() -> Self {
        Self {
            end: DemoEnd::StepCap,
            steps: 0,
            time_s: 0.0,
            wall_s: 0.0,
            states_published: 0,
            plans_received: 0,
            states_skipped_by_daemon: 0,
            ticks_without_new_plan: 0,
            statuses: Default::default(),
            data_bits: Vec::new(),
            classification_error: Vec::new(),
            solve_ms: [f64::NAN; 4],
            round_trip_ms: [f64::NAN; 4],
            overhead_us: [f64::NAN; 4],
            wake_us: [f64::NAN; 4],
            daemon_us: [f64::NAN; 4],
            delivery_us: [f64::NAN; 4],
            min_clearance_m: f64::INFINITY,
            min_clearance_moving_m: f64::INFINITY,
            laps: 0,
            max_plan_gap_ms: 0.0,
            daemon_rss_kb: RssKb::default(),
            robot_rss_kb: RssKb::default(),
            lidar: None,
        }
    }

    /// Whether the run did what it was asked: reached the goal, or soaked for its duration.
    pub fn succeeded(&self) -> bool {
        matches!(self.end, DemoEnd::Goal | DemoEnd::Duration)
    }

    /// The soak figures as report lines: laps, memory of both processes, skipped states, the
    /// largest gap between plans.
    pub fn soak_lines(&self) -> Vec<String> {
        let rss = |r: &RssKb| format!("start {} kB, end {} kB, max {} kB", r.start, r.end, r.max);
        vec![
            format!(
                "  laps {}; largest gap between plans {:.1} ms; {} states skipped by the daemon",
                self.laps, self.max_plan_gap_ms, self.states_skipped_by_daemon
            ),
            format!("  daemon RSS: {}", rss(&self.daemon_rss_kb)),
            format!("  robot RSS:  {}", rss(&self.robot_rss_kb)),
        ]
    }

    fn sample_memory(&mut self, daemon_pid: Option<u32>) {
        if daemon_pid.is_some() {
            self.daemon_rss_kb.sample(rss_kb(daemon_pid));
        }
        self.robot_rss_kb.sample(rss_kb(None));
    }

    /// Fills in the data figures from the ledger and the latency percentiles.
    fn finish(&mut self, scenario: &Scenario, ledger: &DataLedger, latencies: &Latencies) {
        let m = &scenario.mission;
        self.data_bits = m.sensors.iter().zip(&ledger.bits_per_sensor).map(|(x, b)| (x.name.clone(), *b)).collect();
        self.classification_error = m
            .models
            .iter()
            .zip(&ledger.samples_per_model)
            .map(|(md, n)| (md.name.clone(), md.error(md.historical_samples + n)))
            .collect();
        self.solve_ms = Percentiles::of(&latencies.solve).to_array();
        self.round_trip_ms = Percentiles::of(&latencies.round_trip).to_array();
        self.overhead_us = Percentiles::of(&latencies.overhead).to_array();
        self.wake_us = Percentiles::of(&latencies.wake).to_array();
        self.daemon_us = Percentiles::of(&latencies.daemon).to_array();
        self.delivery_us = Percentiles::of(&latencies.delivery).to_array();
    }
}

/// Publishes the scene's obstacles where they are at simulated time `t`, stamped `stamp_ns`,
/// with the motions perception reports for them ([`World::reported_motions`]; none for a static
/// scene).
fn publish_scene(client: &mut Client, world: &World<'_>, t: f64, stamp_ns: u64) -> Result<u64, DemoError> {
    publish_obstacles(client, &world.obstacles_at(t), &world.reported_motions(t), stamp_ns)
}

/// Publishes `obstacles` moving as `motions`, stamped `stamp_ns`.
fn publish_obstacles(
    client: &mut Client,
    obstacles: &[ConvexPolygon2],
    motions: &[ObstacleMotion],
    stamp_ns: u64,
) -> Result<u64, DemoError> {
    let polygons: Vec<Vec<[f64; 2]>> =
        obstacles.iter().map(|o| o.vertices().iter().map(|v| [v.x, v.y]).collect()).collect();
    // The demo's robot is a client: it writes its samples as any robot stack would.
    let motions: Vec<cldnav_schema::MotionWire> = motions
        .iter()
        .map(|m| cldnav_schema::MotionWire {
            vx: m.velocity.x,
            vy: m.velocity.y,
            yaw_rate: m.yaw_rate,
            growth: m.growth,
        })
        .collect();
    client.publish_obstacles_at(&polygons, &motions, stamp_ns).map_err(publish_error("obstacles"))
}

/// The daemon's first answer after [`first_plan_when_ready`] connected: its first replan since
/// it started (no warm start).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FirstPlan {
    /// The daemon's solve time, milliseconds.
    pub solve_ms: f64,
    /// The plan's status, by its wire name.
    pub status: &'static str,
    /// MM iterations.
    pub mm_iterations: u32,
}

/// Connects to the daemon under `prefix` and waits until it answers a state (up to `timeout`).
pub fn connect_when_ready(prefix: &str, start: [f64; 3], timeout: Duration) -> Result<Client, DemoError> {
    first_plan_when_ready(prefix, start, timeout).map(|(client, _)| client)
}

/// [`connect_when_ready`], also saying what the first answer was: `start` (standing) is
/// published until a plan answers it (the daemon may still be starting).
pub fn first_plan_when_ready(
    prefix: &str,
    start: [f64; 3],
    timeout: Duration,
) -> Result<(Client, FirstPlan), DemoError> {
    let mut client =
        Client::connect(prefix).map_err(|source| DemoError::Connect { prefix: prefix.to_string(), source })?;
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        let seq = client.publish_state(start, [0.0, 0.0]).map_err(publish_error("state"))?;
        if let Some(plan) = client.next_plan(Duration::from_millis(200)).map_err(DemoError::Receive)? {
            if plan.state_sequence == seq || plan.state_epoch == client.epoch() {
                let first = FirstPlan {
                    solve_ms: plan.solve_us as f64 * 1e-3,
                    status: plan.status_code().map_or("?", |c| c.name()),
                    mm_iterations: plan.mm_iterations,
                };
                drop(plan);
                return Ok((client, first));
            }
        }
    }
    Err(DemoError::NoDaemon { prefix: prefix.to_string(), timeout })
}

/// Latency samples of the plans that answered their own state (solve time: every plan).
#[derive(Debug, Default)]
struct Latencies {
    solve: Vec<f64>,
    round_trip: Vec<f64>,
    overhead: Vec<f64>,
    wake: Vec<f64>,
    daemon: Vec<f64>,
    delivery: Vec<f64>,
}

/// A state as published: its sequence number and when it left.
struct Sent {
    seq: u64,
    at: Instant,
    at_ns: u64,
}

impl Sent {
    fn publish(client: &mut Client, state: State, control: Control, stamp_ns: u64) -> Result<Self, DemoError> {
        let at = Instant::now();
        let at_ns = cldnav_schema::now_ns();
        let seq = client.publish_state_at(state, control, stamp_ns).map_err(publish_error("state"))?;
        Ok(Self { seq, at, at_ns })
    }
}

/// The newest plan's controls and the time of the state it answers (copied out, so that no
/// shared-memory sample stays borrowed across ticks).
struct CurrentPlan {
    controls: Vec<Control>,
    answered_time: f64,
    status: &'static str,
}

/// What the robot knows about the plans it received, and how it waits for them.
struct PlanBook {
    /// Robot step, seconds.
    dt: f64,
    /// Lockstep mode: wait for the plan answering each state.
    lockstep: bool,
    /// How long to wait for a plan each tick (zero off lockstep).
    wait: Duration,
    /// Poll instead of blocking while waiting.
    spin: bool,
    /// The newest state a plan answered (states before the first one driven here, the readiness
    /// probe's, are not "skipped").
    last_answered: Option<u64>,
    /// The first state driven here.
    first_sequence: Option<u64>,
    current: Option<CurrentPlan>,
    latencies: Latencies,
    /// When the newest plan arrived.
    last_plan_at: Option<Instant>,
    /// The first state of the current lap (soak mode): a plan answering an earlier state is
    /// counted but not driven with, it answers the previous lap's pose.
    lap_start_sequence: u64,
}

impl PlanBook {
    fn new(dt: f64, lockstep: bool, settings: &RobotSettings) -> Self {
        let wait = if lockstep { settings.plan_timeout } else { Duration::ZERO };
        Self {
            dt,
            lockstep,
            wait,
            spin: settings.spin,
            last_answered: None,
            first_sequence: None,
            current: None,
            latencies: Latencies::default(),
            last_plan_at: None,
            lap_start_sequence: 0,
        }
    }

    /// Takes the plans waiting for the robot within the tick's wait (in lockstep until the one
    /// answering `sent`); returns whether a new plan arrived.
    fn receive(&mut self, client: &mut Client, sent: &Sent, s: &mut DemoSummary) -> Result<bool, DemoError> {
        let mut got_new = false;
        let deadline = Instant::now() + self.wait;
        loop {
            let remaining = deadline.saturating_duration_since(Instant::now());
            let spin = if self.spin { remaining } else { Duration::ZERO };
            let Some(plan) = client.next_plan_spin(remaining, spin).map_err(DemoError::Receive)? else { break };
            let floor = self.last_answered.unwrap_or(self.first_sequence.unwrap_or(sent.seq) - 1);
            if plan.state_epoch != client.epoch() || plan.state_sequence <= floor {
                continue;
            }
            self.take(&plan, sent, floor, s);
            got_new = true;
            if !self.lockstep || self.last_answered == Some(sent.seq) {
                break;
            }
        }
        Ok(got_new)
    }

    /// Counts a new plan (answering a state after `floor`) and keeps its controls.
    fn take(&mut self, plan: &PlanSample, sent: &Sent, floor: u64, s: &mut DemoSummary) {
        s.plans_received += 1;
        s.states_skipped_by_daemon += plan.state_sequence.saturating_sub(floor + 1);
        let now = Instant::now();
        if let Some(prev) = self.last_plan_at.replace(now) {
            s.max_plan_gap_ms = s.max_plan_gap_ms.max(now.duration_since(prev).as_secs_f64() * 1e3);
        }
        self.last_answered = Some(plan.state_sequence);
        let name = plan.status_code().map_or("unknown", |c| c.name()).to_string();
        *s.statuses.entry(name).or_default() += 1;
        let solve_ms = plan.solve_us as f64 * 1e-3;
        let l = &mut self.latencies;
        l.solve.push(solve_ms);
        if plan.state_sequence == sent.seq {
            let rt = sent.at.elapsed().as_secs_f64() * 1e3;
            l.round_trip.push(rt);
            l.overhead.push((rt - solve_ms) * 1e3);
            let got_ns = cldnav_schema::now_ns();
            l.wake.push(plan.received_ns.saturating_sub(sent.at_ns) as f64 * 1e-3);
            l.daemon.push((plan.stamp_ns.saturating_sub(plan.received_ns) as f64 * 1e-3) - plan.solve_us as f64);
            l.delivery.push(got_ns.saturating_sub(plan.stamp_ns) as f64 * 1e-3);
        }
        let answered_time = plan.state_sequence.saturating_sub(self.first_sequence.unwrap_or(1)) as f64 * self.dt;
        let status = plan.status_code().map_or("unknown", |c| c.name());
        if plan.state_sequence >= self.lap_start_sequence {
            self.current = Some(CurrentPlan { controls: plan.controls().to_vec(), answered_time, status });
        }
    }

    /// The control the newest plan prescribes at `sim_time` (zero without a plan).
    fn control_at(&self, sim_time: f64, t0: f64) -> Control {
        match &self.current {
            Some(CurrentPlan { controls, answered_time, .. }) if !controls.is_empty() => {
                let k = (((sim_time - answered_time) / t0).floor().max(0.0) as usize).min(controls.len() - 1);
                controls[k]
            }
            _ => [0.0, 0.0],
        }
    }

    /// The newest plan's status name (`none` before the first plan).
    fn last_status(&self) -> &'static str {
        self.current.as_ref().map_or("none", |c| c.status)
    }
}

/// Drives the scenario's mission against a running daemon; `progress` gets (step, distance to
/// goal, status of the last plan).
pub fn drive(
    client: &mut Client,
    scenario: &Scenario,
    settings: &RobotSettings,
    mut progress: impl FnMut(usize, f64, &str),
) -> Result<DemoSummary, DemoError> {
    let world = World::new(scenario);
    let t0 = scenario.mission.settings.step_s;
    let sim_epoch = cldnav_schema::now_ns();
    let mut lidar = match settings.sensing {
        Sensing::Truth => None,
        Sensing::Lidar { mapped } => Some(LidarSensing::new(scenario, mapped).map_err(DemoError::Perception)?),
    };
    if lidar.is_none() {
        publish_scene(client, &world, 0.0, sim_epoch)?;
    }
    let lockstep = (settings.rate_hz * t0 - 1.0).abs() < 1e-9;
    let dt = if lockstep { t0 } else { 1.0 / settings.rate_hz };
    let mut ledger = world.empty_ledger();
    let mut state = scenario.start;
    let mut state_before = state;
    let mut control = [0.0, 0.0];
    let wall_start = Instant::now();
    let mut s = DemoSummary::empty();
    let mut book = PlanBook::new(dt, lockstep, settings);
    let mut consecutive_misses = 0;
    s.sample_memory(settings.daemon_pid);
    let mut last_memory_sample = Instant::now();
    for step in 0..settings.max_steps {
        if settings.duration.is_some_and(|d| wall_start.elapsed() >= d) {
            s.end = DemoEnd::Duration;
            break;
        }
        if last_memory_sample.elapsed() >= Duration::from_secs(1) {
            s.sample_memory(settings.daemon_pid);
            last_memory_sample = Instant::now();
        }
        if world.at_goal(&state) {
            s.laps += 1;
            if settings.duration.is_none() {
                s.end = DemoEnd::Goal;
                break;
            }
            // Soak: the next lap from the start; the plans in hand answer the old lap.
            state = scenario.start;
            state_before = state;
            control = [0.0, 0.0];
            book.current = None;
            book.lap_start_sequence = u64::MAX;
        }
        let sim_time = step as f64 * dt;
        let stamp_ns = sim_epoch + (sim_time * 1e9) as u64;
        if let Some(l) = lidar.as_mut() {
            l.scan_through_step(&world, sim_time, state_before, control, dt);
            let (obstacles, motions, seen_at) = l.obstacles(sim_time);
            publish_obstacles(client, &obstacles, &motions, sim_epoch + (seen_at.max(0.0) * 1e9) as u64)?;
        } else if world.has_movers() {
            // Perception reports the movers every tick, stamped like the state.
            publish_scene(client, &world, sim_time, stamp_ns)?;
        }
        let sent = Sent::publish(client, state, control, stamp_ns)?;
        s.states_published += 1;
        book.first_sequence.get_or_insert(sent.seq);
        if book.lap_start_sequence == u64::MAX {
            book.lap_start_sequence = sent.seq;
        }
        if book.receive(client, &sent, &mut s)? {
            consecutive_misses = 0;
        } else {
            s.ticks_without_new_plan += 1;
            consecutive_misses += 1;
            if consecutive_misses * (dt * 1e3) as u64 > 3000 || (lockstep && consecutive_misses > 3) {
                s.end = DemoEnd::NoPlans;
                break;
            }
        }
        control = book.control_at(sim_time, t0);
        let next = world.step(&mut ledger, &state, control, sim_time, dt);
        state_before = state;
        state = next.state;
        s.steps = step + 1;
        s.min_clearance_m = s.min_clearance_m.min(next.clearance);
        if let Some(a) = next.closest_moving {
            s.min_clearance_moving_m = s.min_clearance_moving_m.min(a.distance);
        }
        progress(step, world.distance_to_goal(&state), book.last_status());
        if next.collided() {
            s.end = DemoEnd::Collision;
            break;
        }
        if !settings.fast {
            let due = Duration::from_secs_f64((step + 1) as f64 * dt);
            if let Some(rest) = due.checked_sub(wall_start.elapsed()) {
                std::thread::sleep(rest);
            }
        }
    }
    if s.end == DemoEnd::StepCap && world.at_goal(&state) {
        s.end = DemoEnd::Goal;
        s.laps += 1;
    }
    s.sample_memory(settings.daemon_pid);
    s.time_s = s.steps as f64 * dt;
    s.wall_s = wall_start.elapsed().as_secs_f64();
    s.finish(scenario, &ledger, &book.latencies);
    s.lidar = lidar.map(|l| l.report());
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_is_read_from_proc_and_sampled() {
        let own = rss_kb(None).expect("VmRSS of this process");
        assert!(own > 100, "{own} kB");
        assert_eq!(rss_kb(Some(std::process::id())).map(|k| k > 100), Some(true));
        assert_eq!(rss_kb(Some(u32::MAX)), None, "no such process");
        let mut r = RssKb::default();
        for kb in [Some(10), None, Some(30), Some(20)] {
            r.sample(kb);
        }
        assert_eq!(r, RssKb { start: 10, end: 20, max: 30 });
    }
}
