//! cmd_vel from the newest plan: the control valid now, or zero and the reason.
//!
//! Control `k` of a plan holds from `k T0` after the stamp of the state it answers (the last one
//! holds after the horizon). Zero is sent, with its reason, when there is no plan, when the
//! newest is older than `plan_timeout_s` or the odometry older than `odom_timeout_s`, on a
//! refusal (`BadInput`, `StaleInput`), on `Unsafe`, on `InCollision` without a recovery plan,
//! and on `Stalled` after `stalled_grace_s` (before it the plan is followed: the planner may be
//! turning the robot round to another route). `Escape`, `Infeasible` (a braking plan) and an
//! `InCollision` recovery plan are followed.

use std::time::{Duration, Instant};

use cldnav_schema::{PlanSample, PlanStatusCode, ProgressCode};

use crate::settings::Settings;

/// What the bridge keeps of the newest plan (copied out of shared memory).
#[derive(Debug, Clone, PartialEq)]
pub struct HeldPlan {
    /// Its status (`None`: an unknown code, treated as a refusal).
    pub status: Option<PlanStatusCode>,
    /// Its progress state.
    pub progress: Option<ProgressCode>,
    /// Its reason text.
    pub reason: String,
    /// The stamp of the state it answers, ns since the Unix epoch.
    pub answered_ns: u64,
    /// `s_0 .. s_H`.
    pub states: Vec<[f64; 3]>,
    /// `u_0 .. u_{H-1}`.
    pub controls: Vec<[f64; 2]>,
    /// The daemon's solve time, microseconds.
    pub solve_us: u64,
    /// When the bridge received it.
    pub received: Instant,
}

impl HeldPlan {
    /// A copy of `plan`, answering a state stamped `answered_ns`, received at `received`.
    pub fn new(plan: &PlanSample, answered_ns: u64, received: Instant) -> Self {
        Self {
            status: plan.status_code(),
            progress: plan.progress_code(),
            reason: plan.reason(),
            answered_ns,
            states: plan.states().to_vec(),
            controls: plan.controls().to_vec(),
            solve_us: plan.solve_us,
            received,
        }
    }

    /// The status's name (`unknown` for a code this bridge does not know).
    pub fn status_name(&self) -> &'static str {
        self.status.map_or("unknown", |s| s.name())
    }
}

/// The command to send, and why it is zero when it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// `(v, omega)`.
    pub control: [f64; 2],
    /// Why the robot is held (`None`: the plan is followed).
    pub held: Option<String>,
    /// Whether it is held because the planner reports a stall.
    pub stalled: bool,
}

impl Command {
    /// Zero, for `why`.
    pub fn hold(why: impl Into<String>) -> Self {
        Self { control: [0.0, 0.0], held: Some(why.into()), stalled: false }
    }
}

/// Inputs of the choice besides the plan.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    /// Now, ns since the Unix epoch (the clock of the odometry stamps).
    pub now_ns: u64,
    /// Now, monotonic.
    pub now: Instant,
    /// Age of the newest odometry (`None`: none yet).
    pub odom_age: Option<Duration>,
    /// Since when the plans have said `Stalled` without a break (`None`: the newest does not).
    pub stalled_since: Option<Instant>,
}

/// The command for `plan` at `clock` under `settings`.
pub fn command(plan: Option<&HeldPlan>, clock: Clock, settings: &Settings) -> Command {
    let Some(age) = clock.odom_age else { return Command::hold("no odometry yet") };
    if age.as_secs_f64() > settings.odom_timeout_s {
        return Command::hold(format!("no odometry for {:.2} s", age.as_secs_f64()));
    }
    let Some(plan) = plan else { return Command::hold("no plan yet") };
    let plan_age = clock.now.saturating_duration_since(plan.received).as_secs_f64();
    if plan_age > settings.plan_timeout_s {
        return Command::hold(format!("no plan for {plan_age:.2} s"));
    }
    let reason =
        |what: &str| if plan.reason.is_empty() { what.to_string() } else { format!("{what}: {}", plan.reason) };
    match plan.status {
        Some(PlanStatusCode::BadInput | PlanStatusCode::StaleInput) | None => return Command::hold(reason("refused")),
        Some(PlanStatusCode::Unsafe) => return Command::hold(reason("unsafe")),
        Some(PlanStatusCode::InCollision) if plan.controls.is_empty() => {
            return Command::hold(reason("in collision, no recovery plan"))
        }
        Some(PlanStatusCode::Stalled) => {
            let stalled = clock.stalled_since.map_or(0.0, |t| clock.now.saturating_duration_since(t).as_secs_f64());
            if stalled > settings.stalled_grace_s {
                return Command { stalled: true, ..Command::hold(reason(&format!("stalled for {stalled:.1} s"))) };
            }
        }
        _ => {}
    }
    let Some(last) = plan.controls.last() else { return Command::hold(reason("empty plan")) };
    let since = clock.now_ns.saturating_sub(plan.answered_ns) as f64 * 1e-9;
    let k = (since / settings.plan_step_s).floor() as usize;
    Command { control: *plan.controls.get(k).unwrap_or(last), held: None, stalled: false }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(status: PlanStatusCode, received: Instant) -> HeldPlan {
        HeldPlan {
            status: Some(status),
            progress: Some(ProgressCode::Advancing),
            reason: String::new(),
            answered_ns: 1_000_000_000,
            states: vec![[0.0; 3]; 4],
            controls: vec![[0.1, 0.0], [0.2, 0.0], [0.3, 0.1]],
            solve_us: 5000,
            received,
        }
    }

    fn clock(now_ns: u64, now: Instant) -> Clock {
        Clock { now_ns, now, odom_age: Some(Duration::from_millis(10)), stalled_since: None }
    }

    #[test]
    fn the_control_valid_now_is_sent() {
        let s = Settings::default();
        let t = Instant::now();
        let p = plan(PlanStatusCode::Ok, t);
        assert_eq!(command(Some(&p), clock(1_000_000_000, t), &s).control, [0.1, 0.0]);
        assert_eq!(command(Some(&p), clock(1_250_000_000, t), &s).control, [0.2, 0.0]);
        // After the horizon the last control holds.
        assert_eq!(command(Some(&p), clock(3_000_000_000, t), &s).control, [0.3, 0.1]);
        assert_eq!(command(Some(&plan(PlanStatusCode::Escape, t)), clock(1_000_000_000, t), &s).held, None);
    }

    #[test]
    fn refusals_unsafe_timeouts_and_long_stalls_hold_the_robot_with_a_reason() {
        let s = Settings::default();
        let t = Instant::now();
        for status in [PlanStatusCode::BadInput, PlanStatusCode::StaleInput, PlanStatusCode::Unsafe] {
            let c = command(Some(&plan(status, t)), clock(1_000_000_000, t), &s);
            assert_eq!(c.control, [0.0, 0.0]);
            assert!(c.held.is_some());
        }
        let mut p = plan(PlanStatusCode::InCollision, t);
        assert_eq!(command(Some(&p), clock(1_000_000_000, t), &s).held, None, "a recovery plan is followed");
        p.controls.clear();
        assert!(command(Some(&p), clock(1_000_000_000, t), &s).held.unwrap().contains("no recovery"));
        let late = t + Duration::from_secs(1);
        assert!(command(Some(&plan(PlanStatusCode::Ok, t)), clock(1_000_000_000, late), &s)
            .held
            .unwrap()
            .contains("no plan for"));
        let mut c = clock(1_000_000_000, t);
        c.odom_age = Some(Duration::from_secs(2));
        assert!(command(Some(&plan(PlanStatusCode::Ok, t)), c, &s).held.unwrap().contains("no odometry"));
        c.odom_age = None;
        assert!(command(None, c, &s).held.is_some());
        let stalled = plan(PlanStatusCode::Stalled, late);
        let mut c = clock(1_000_000_000, late);
        c.stalled_since = Some(late - Duration::from_secs(1));
        assert_eq!(command(Some(&stalled), c, &s).held, None, "within the grace");
        c.stalled_since = Some(t);
        let s = Settings { stalled_grace_s: 0.5, ..Settings::default() };
        assert!(command(Some(&stalled), c, &s).held.unwrap().starts_with("stalled for 1.0 s"));
    }
}
