//! Replays a closed-loop run up to step N and prints that replan's MM iterations (debug aid).
//! Usage: cargo run --release --example replan_debug -- <scheme> <step>
use cldnav::model::learning::DataLedger;
use cldnav::planner::scheme::Scheme;
use cldnav::planner::{Planner, RobotState, Snapshot, WarmStart};
use cldnav::scenario::Scenario;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scheme = Scheme::parse(&args[1]).expect("scheme");
    let target: usize = args[2].parse().expect("step");
    let mut sc = Scenario::load("factory").expect("scenario");
    sc.mission.scheme = scheme;
    let m = &sc.mission;
    let mut planner = Planner::new();
    let mut warm = WarmStart::default();
    let ledger = DataLedger::new(m.sensors.len(), m.models.len());
    let mut state = sc.start;
    let mut control = [0.0, 0.0];
    for i in 0..=target {
        let snap = Snapshot {
            state: RobotState { pose: state, control, time_s: i as f64 * m.settings.step_s },
            obstacles: &sc.obstacles,
            mission: m,
            ledger: &ledger,
        };
        let out = planner.plan(&snap, &mut warm);
        if i == target {
            println!("{}", serde_json::to_string_pretty(&out.diagnostics).unwrap());
            println!("status {:?}", out.status);
            println!("clearance {:?}", out.plan.clearance);
            println!("states {:?}", out.plan.states);
        }
        if i + 1 == target {
            let mut c = out.plan.controls[1..].to_vec();
            c.push(*c.last().unwrap());
            let next = m.robot.kinematics.step(state, out.plan.controls[0], m.settings.step_s);
            let roll = m.robot.kinematics.rollout(next, &c, m.settings.step_s);
            let cl = cldnav::planner::verify::clearances(&m.robot, &roll, &sc.obstacles);
            println!("prev plan clearance {:?}", out.plan.clearance);
            println!("shifted clearance   {:?}", cl);
            println!("prev states {:?}", &out.plan.states[..4]);
            println!("next {:?} roll {:?}", next, &roll[..3]);
        }
        control = out.plan.controls[0];
        state = m.robot.kinematics.step(state, control, m.settings.step_s);
    }
}
