//! The simulated robot of `cldnav demo`: a separate process from the daemon, talking to it only
//! through the client crate (shared memory). It publishes the scene's obstacles and its state,
//! drives with the plans it receives (exact robot model), integrates the true channel into a
//! data ledger, and reports latency percentiles.
//!
//! At `rate_hz = 1 / T0` (the paper's 5 Hz) it runs in lockstep: publish the state, wait for the
//! plan that answers it, apply its first control for T0. At a higher rate it publishes a state
//! every `1 / rate_hz` seconds and applies the newest plan's control for the elapsed time; the
//! daemon always plans from the newest state, so states it skipped are counted, not queued.

use std::time::{Duration, Instant};

use cldnav_client::Client;
use serde::Serialize;

use crate::model::geometry::{separation, Pose2};
use crate::model::kinematics::position;
use crate::model::learning::{credit_step, DataLedger};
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
    /// Bits received per sensor.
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
}

/// Connects to the daemon under `prefix` and waits until it answers a state (up to `timeout`).
pub fn connect_when_ready(prefix: &str, start: [f64; 3], timeout: Duration) -> Result<Client, String> {
    let mut client = Client::connect(prefix).map_err(|e| e.to_string())?;
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        let seq = client.publish_state(start, [0.0, 0.0]).map_err(|e| e.to_string())?;
        if let Some(plan) = client.next_plan(Duration::from_millis(200)).map_err(|e| e.to_string())? {
            if plan.state_sequence == seq || plan.state_epoch == client.epoch() {
                return Ok(client);
            }
        }
    }
    Err(format!("no daemon answered on prefix {prefix} within {timeout:?}"))
}

/// Drives the scenario's mission against a running daemon; `progress` gets (step, distance to
/// goal, status of the last plan).
pub fn drive(
    client: &mut Client,
    scenario: &Scenario,
    settings: &RobotSettings,
    mut progress: impl FnMut(usize, f64, &str),
) -> Result<DemoSummary, String> {
    let m = &scenario.mission;
    let t0 = m.settings.step_s;
    let polygons: Vec<Vec<[f64; 2]>> =
        scenario.obstacles.iter().map(|o| o.vertices().iter().map(|v| [v.x, v.y]).collect()).collect();
    client.publish_obstacles(&polygons).map_err(|e| e.to_string())?;
    let lockstep = (settings.rate_hz * t0 - 1.0).abs() < 1e-9;
    let dt = if lockstep { t0 } else { 1.0 / settings.rate_hz };
    let mut ledger = DataLedger::new(m.sensors.len(), m.models.len());
    let mut state = scenario.start;
    let mut control = [0.0, 0.0];
    let wall_start = Instant::now();
    let sim_epoch = cldnav_schema::now_ns();
    let mut s = DemoSummary {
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
    };
    let (mut solve, mut round_trip, mut overhead) = (Vec::new(), Vec::new(), Vec::new());
    let (mut wake, mut daemon, mut delivery) = (Vec::new(), Vec::new(), Vec::new());
    // States before the first one driven here (the readiness probe) are not "skipped".
    let mut last_answered: Option<u64> = None;
    let mut first_sequence: Option<u64> = None;
    // The controls of the newest plan and the time of the state it answers (copied out, so that
    // no shared-memory sample stays borrowed across ticks).
    let mut current: Option<(Vec<[f64; 2]>, f64, &'static str)> = None;
    let mut consecutive_misses = 0;
    for step in 0..settings.max_steps {
        if (position(&state) - m.goal()).norm() <= m.goal_tolerance {
            s.end = DemoEnd::Goal;
            break;
        }
        let sim_time = step as f64 * dt;
        let stamp = sim_epoch + (sim_time * 1e9) as u64;
        let sent = Instant::now();
        let sent_ns = cldnav_schema::now_ns();
        let seq = client.publish_state_at(state, control, stamp).map_err(|e| e.to_string())?;
        s.states_published += 1;
        first_sequence.get_or_insert(seq);
        let mut got_new = false;
        let wait = if lockstep { settings.plan_timeout } else { Duration::ZERO };
        let deadline = Instant::now() + wait;
        loop {
            let remaining = deadline.saturating_duration_since(Instant::now());
            let spin = if settings.spin { remaining } else { Duration::ZERO };
            let Some(plan) = client.next_plan_spin(remaining, spin).map_err(|e| e.to_string())? else { break };
            let floor = last_answered.unwrap_or(first_sequence.unwrap_or(seq) - 1);
            if plan.state_epoch != client.epoch() || plan.state_sequence <= floor {
                continue;
            }
            s.plans_received += 1;
            s.states_skipped_by_daemon += plan.state_sequence - floor - 1;
            last_answered = Some(plan.state_sequence);
            let name = plan.status_code().map_or("unknown", |c| c.name()).to_string();
            *s.statuses.entry(name).or_default() += 1;
            let solve_ms = plan.solve_us as f64 * 1e-3;
            solve.push(solve_ms);
            if plan.state_sequence == seq {
                let rt = sent.elapsed().as_secs_f64() * 1e3;
                round_trip.push(rt);
                overhead.push((rt - solve_ms) * 1e3);
                let got_ns = cldnav_schema::now_ns();
                wake.push(plan.received_ns.saturating_sub(sent_ns) as f64 * 1e-3);
                daemon.push((plan.stamp_ns.saturating_sub(plan.received_ns) as f64 * 1e-3) - plan.solve_us as f64);
                delivery.push(got_ns.saturating_sub(plan.stamp_ns) as f64 * 1e-3);
            }
            let answered_time = (plan.state_sequence - first_sequence.unwrap_or(1)) as f64 * dt;
            let status = plan.status_code().map_or("unknown", |c| c.name());
            current = Some((plan.controls().to_vec(), answered_time, status));
            got_new = true;
            if !lockstep || last_answered == Some(seq) {
                break;
            }
        }
        if !got_new {
            s.ticks_without_new_plan += 1;
            consecutive_misses += 1;
            if consecutive_misses * (dt * 1e3) as u64 > 3000 || (lockstep && consecutive_misses > 3) {
                s.end = DemoEnd::NoPlans;
                break;
            }
        } else {
            consecutive_misses = 0;
        }
        // The control the newest plan prescribes now.
        control = match &current {
            Some((controls, answered_time, _)) if !controls.is_empty() => {
                let k = (((sim_time - answered_time) / t0).floor().max(0.0) as usize).min(controls.len() - 1);
                controls[k]
            }
            _ => [0.0, 0.0],
        };
        let next = m.robot.kinematics.step(state, control, dt);
        credit_step(&mut ledger, &m.sensors, &m.models, &m.link, position(&state), position(&next), dt);
        state = next;
        s.steps = step + 1;
        let pose = Pose2::new(state[0], state[1], state[2]);
        let clearance = scenario
            .obstacles
            .iter()
            .map(|o| separation(&m.robot.footprint, pose, o).distance)
            .fold(f64::INFINITY, f64::min);
        s.min_clearance_m = s.min_clearance_m.min(clearance);
        let last_status = current.as_ref().map_or("none", |c| c.2);
        progress(step, (position(&state) - m.goal()).norm(), last_status);
        if clearance <= 0.0 {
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
    if s.end == DemoEnd::StepCap && (position(&state) - m.goal()).norm() <= m.goal_tolerance {
        s.end = DemoEnd::Goal;
    }
    s.time_s = s.steps as f64 * dt;
    s.wall_s = wall_start.elapsed().as_secs_f64();
    s.data_bits = m.sensors.iter().zip(&ledger.bits_per_sensor).map(|(x, b)| (x.name.clone(), *b)).collect();
    s.classification_error = m
        .models
        .iter()
        .zip(&ledger.samples_per_model)
        .map(|(md, n)| (md.name.clone(), md.error(md.historical_samples + n)))
        .collect();
    s.solve_ms = Percentiles::of(&solve).to_array();
    s.round_trip_ms = Percentiles::of(&round_trip).to_array();
    s.overhead_us = Percentiles::of(&overhead).to_array();
    s.wake_us = Percentiles::of(&wake).to_array();
    s.daemon_us = Percentiles::of(&daemon).to_array();
    s.delivery_us = Percentiles::of(&delivery).to_array();
    Ok(s)
}
