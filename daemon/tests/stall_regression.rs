//! Issue 11's regression scenes (docs/experiments/stall-*.toml), one per class of silent
//! standstill: the paper's cost with speed weight 0 (CLD), a gap narrower than the robot's
//! width plus 2 d_min (RDA), a goal in a pocket PMM+Commu's discs cannot enter, a car that
//! cannot turn in time. On each, the run either reaches the goal or reports `Stalled` within the
//! stall window after the robot stops, and no run stands still for longer than the window
//! without a `Stalled` (or `waiting`) plan.

use cldnav::planner::scheme::Scheme;
use cldnav::scenario::Scenario;
use cldnav::sim::closed_loop::{run, EndReason, RunLimits};
use cldnav::sim::summary::{silent_standstill, RunSummary};

fn scene(file: &str) -> Scenario {
    let path = format!("{}/../docs/experiments/{file}", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn check(file: &str, scheme: Scheme, max_steps: usize) -> (EndReason, RunSummary) {
    let mut sc = scene(file);
    sc.mission.scheme = scheme;
    let limits = RunLimits { max_steps, ..RunLimits::default() };
    let r = run(&sc, &limits, |_, _, _| {});
    let summary = RunSummary::of(&sc, scheme, &r);
    println!(
        "{file} / {scheme}: {:?} after {} steps ({:.1} s); {} stalled plans, first {:?} s after the standstill",
        r.end, summary.steps, summary.time_s, summary.stalled_plans, summary.stall_report_delay_s
    );
    assert_eq!(summary.collisions, 0, "{file}: collided");
    assert_eq!(silent_standstill(&sc, &r), None, "{file}: stood still in silence (step, seconds)");
    let window = sc.mission.settings.stall_window_s;
    match r.end {
        EndReason::Goal => {}
        EndReason::Stalled | EndReason::Deadlock | EndReason::StepCap => {
            let delay = summary.stall_report_delay_s.unwrap_or_else(|| panic!("{file}: {:?} without a report", r.end));
            assert!(delay <= window + sc.mission.settings.step_s + 1e-9, "{file}: reported {delay} s after stopping");
            assert_ne!(r.end, EndReason::Deadlock, "{file}: the simulator noticed the deadlock before the planner");
        }
        other => panic!("{file}: ended by {other:?}"),
    }
    (r.end, summary)
}

/// Every scheme on the scene; the runs' ends, in `Scheme::ALL` order.
fn check_all(file: &str) -> Vec<(Scheme, EndReason)> {
    Scheme::ALL.into_iter().map(|s| (s, check(file, s, 160).0)).collect()
}

#[test]
fn speed_weight_zero_reaches_the_goal_or_reports() {
    check_all("stall-speed0.toml");
}

#[test]
fn a_gap_narrower_than_the_robot_is_gone_round_or_reported() {
    check_all("stall-narrow-gap.toml");
}

#[test]
fn pmm_commu_parked_short_of_the_goal_is_reported() {
    let ends = check_all("stall-pocket.toml");
    assert!(ends.contains(&(Scheme::PmmCommu, EndReason::Stalled)), "the discs cannot enter the pocket: {ends:?}");
}

#[test]
fn a_car_that_cannot_turn_in_time_reaches_the_goal_or_reports() {
    check_all("stall-car.toml");
}

/// The car of `stall-car.toml` in the open, standing at (1, 5) heading east with its goal at
/// (4, 7): inside its left turning circle (radius 5.49 m), so no forward path reaches it.
fn car_beside_its_goal(reverse: bool) -> Scenario {
    let mut sc = scene("stall-car.toml");
    sc.obstacles.clear();
    sc.start = [1.0, 5.0, 0.0];
    sc.mission.reference =
        vec![cldnav::model::geometry::Vec2::new(1.0, 5.0), cldnav::model::geometry::Vec2::new(4.0, 7.0)];
    if reverse {
        sc.mission.robot.limits.min[0] = -1.0;
    }
    sc
}

#[test]
fn a_car_that_can_reverse_backs_up_to_reach_a_goal_beside_it() {
    let limits = RunLimits { max_steps: 160, ..RunLimits::default() };
    let sc = car_beside_its_goal(true);
    let r = run(&sc, &limits, |_, _, _| {});
    let reversed = r.steps.iter().any(|s| s.control[0] < -0.1);
    println!("car beside its goal, reverse allowed: {:?} after {} steps, reversed {reversed}", r.end, r.steps.len());
    assert_eq!(r.end, EndReason::Goal);
    assert!(reversed, "reached the goal without reversing: the scene does not test the manoeuvre");
    assert_eq!(silent_standstill(&sc, &r), None);
    let sc = car_beside_its_goal(false);
    let r = run(&sc, &limits, |_, _, _| {});
    let summary = RunSummary::of(&sc, sc.mission.scheme, &r);
    println!(
        "car beside its goal, no reverse: {:?} after {} steps, {} stalled plans",
        r.end,
        r.steps.len(),
        summary.stalled_plans
    );
    assert!(r.steps.iter().all(|s| s.control[0] >= 0.0));
    assert_eq!(silent_standstill(&sc, &r), None);
    assert_ne!(r.end, EndReason::Deadlock, "a deadlock without a report");
}

/// Issue 23, finding 6: `demo --rate-hz 50` in soak mode published about 144 `Stalled` plans
/// ("no descent") per lap on a robot that finished every lap. At the goal the demo puts the
/// robot back at the start; the progress monitor's window then still held the previous lap's
/// samples at the goal, so the robot seemed to have lost the whole lap. A robot moved farther
/// than it could drive is a new start for the monitor: no `Stalled` plan until a window of the
/// new lap says so.
#[test]
fn a_robot_put_back_at_the_start_after_a_lap_is_not_reported_stalled() {
    use cldnav::planner::{PlanStatus, Planner, RobotState, Snapshot, WarmStart};
    let mut sc = Scenario::load("factory").expect("built in");
    // What is tested is the progress monitor, not the machine: with the wall-clock deadline a
    // loaded machine (the test command runs tests in parallel) cut replans short and the first
    // lap did not end within its 40 s.
    sc.mission.settings.deadline = cldnav::planner::settings::Deadline::Off;
    let m = &sc.mission;
    let ledger = m.empty_ledger();
    let (mut planner, mut warm) = (Planner::new(), WarmStart::default());
    let dt = 0.02; // 50 Hz, as the soak publishes states
                   // The first lap from near the goal, the second from the start for 5 s (the window is 3 s).
    let (mut pose, mut control, mut laps) = ([17.0, 5.0, 0.0], [0.0, 0.0], 0);
    let (mut stalled, mut second_lap_steps) = (Vec::new(), 0);
    for k in 0..2000 {
        let time_s = k as f64 * dt;
        let snap = Snapshot::new(RobotState { pose, control, time_s }, &sc.obstacles, m, &ledger);
        let out = planner.plan(&snap, &mut warm);
        if let PlanStatus::Stalled(reason) = &out.status {
            stalled.push(format!("{time_s:.2} s, lap {laps}: {reason}"));
        }
        control = out.plan.controls.first().copied().unwrap_or([0.0, 0.0]);
        pose = *m.robot.kinematics.rollout(pose, &[control], dt).last().expect("a state");
        let goal = m.goal();
        if laps == 0 && (pose[0] - goal.x).hypot(pose[1] - goal.y) <= m.goal_tolerance {
            laps = 1;
            (pose, control) = (sc.start, [0.0, 0.0]);
        }
        second_lap_steps += usize::from(laps == 1);
        if second_lap_steps * 20 >= 5000 {
            break;
        }
    }
    assert_eq!(second_lap_steps, 250, "the first lap ended and the second ran 5 s");
    assert!(pose[0] > sc.start[0] + 2.0, "the second lap advances: {pose:?}");
    assert!(stalled.is_empty(), "{} Stalled plans: {:?}", stalled.len(), &stalled[..stalled.len().min(3)]);
}
