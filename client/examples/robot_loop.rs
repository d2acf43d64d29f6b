//! A complete robot loop against the cldnav daemon: publish the obstacles you perceive and the
//! state you measure, wait for the plan that answers it, apply its first control, repeat.
//!
//! Run a daemon first (`cargo run --release -- daemon --scenario factory`), then
//! `cargo run --release -p cldnav-client --example robot_loop -- [prefix] [steps]`.
//! The robot here is a unicycle integrated for T0 = 0.2 s per plan; replace `drive` with your
//! robot's interface.

use std::time::Duration;

use cldnav_client::schema::PlanStatusCode;
use cldnav_client::{Client, MotionWire};

const T0: f64 = 0.2;

/// Stand-in for perception of a moving obstacle: a 1.0 x 0.6 m cart shuttling across the
/// aisle at x = 7 m, 0.5 m/s between y = 2 m and y = 8 m. Returns its polygon and its velocity
/// at time `t` (seconds): what a tracker reports, the current pose and the current velocity.
fn cart(t: f64) -> (Vec<[f64; 2]>, MotionWire) {
    let (low, high, speed) = (2.0, 8.0, 0.5);
    let period = 2.0 * (high - low) / speed;
    let phase = t.rem_euclid(period) * speed;
    let (y, vy) = if phase <= high - low { (low + phase, speed) } else { (high - (phase - (high - low)), -speed) };
    let (hx, hy) = (0.5, 0.3);
    let polygon = vec![[7.0 - hx, y - hy], [7.0 + hx, y - hy], [7.0 + hx, y + hy], [7.0 - hx, y + hy]];
    (polygon, MotionWire::velocity(0.0, vy))
}

/// Stand-in for the robot: integrates a unicycle for one step.
fn drive(pose: [f64; 3], control: [f64; 2]) -> [f64; 3] {
    let [v, omega] = control;
    [pose[0] + v * T0 * pose[2].cos(), pose[1] + v * T0 * pose[2].sin(), pose[2] + omega * T0]
}

/// Stand-in for the robot: commands zero speed and zero turn rate.
fn drive_stop() {
    eprintln!("robot: stop");
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let prefix = args.next().unwrap_or_else(|| "cldnav".to_string());
    let steps: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(usize::MAX);
    let mut client = Client::connect(&prefix)?;
    // Perception: the obstacles around the robot (convex polygons, world frame). The daemon
    // refuses an obstacle set stamped more than 1 s ago, so perception publishes at least once
    // a second; here, with every state. Each obstacle carries its motion (static: zero); the
    // daemon predicts a moving one along the horizon.
    let crate_box = vec![[3.4, 4.7], [4.6, 4.7], [4.6, 5.7], [3.4, 5.7]];
    let mut pose = [1.0, 5.0, 0.0];
    let mut control = [0.0, 0.0];
    for step in 0..steps {
        if client.node().wait(Duration::ZERO).is_err() {
            break; // SIGINT or SIGTERM
        }
        let (cart_polygon, cart_motion) = cart(step as f64 * T0);
        client.publish_obstacles(&[crate_box.clone(), cart_polygon], &[MotionWire::STATIC, cart_motion])?;
        let sequence = client.publish_state(pose, control)?;
        // Blocks on the plan-ready event. With a core to spare, `next_plan_spin(timeout, timeout)`
        // polls instead and saves the process's wake-up (~100 us on a virtual machine).
        let answer = match client.next_plan(Duration::from_secs(1)) {
            Err(cldnav_client::ReceiveError::Interrupted) => break, // SIGINT or SIGTERM
            answer => answer?,
        };
        match answer {
            Some(plan) if plan.state_sequence == sequence => {
                match plan.status_code() {
                    Some(PlanStatusCode::Ok | PlanStatusCode::Degraded) => control = plan.controls()[0],
                    Some(PlanStatusCode::Escape) => {
                        // Braking would be struck by a mover: the plan is the escape; follow it.
                        eprintln!("step {step}: escape: {}", plan.reason());
                        control = plan.controls()[0];
                    }
                    Some(PlanStatusCode::Unsafe | PlanStatusCode::Infeasible) => {
                        control = plan.controls().first().copied().unwrap_or([0.0, 0.0]);
                        // a braking plan
                    }
                    Some(PlanStatusCode::InCollision) => {
                        // The footprint touches or overlaps an obstacle: this loop stops the robot
                        // and hands over. The plan attached is the daemon's recovery plan (backing
                        // out straight, or braking); a robot with a supervised recovery behaviour
                        // may follow it, watching its bumpers, instead of stopping.
                        drive_stop();
                        return Err(format!(
                            "step {step}: the robot at {pose:.3?} touches or overlaps an obstacle ({}); \
                             stopped, free it before restarting",
                            plan.reason()
                        )
                        .into());
                    }
                    other => {
                        eprintln!("step {step}: no plan to follow ({other:?}): {}", plan.reason());
                        control = [0.0, 0.0];
                    }
                }
                println!("step {step}: pose {pose:.2?} control {control:.2?} solve {} us", plan.solve_us);
            }
            Some(plan) => eprintln!("step {step}: plan answers state {}, not {sequence}", plan.state_sequence),
            None => {
                eprintln!("step {step}: no plan within 1 s; stopping the robot");
                control = [0.0, 0.0];
            }
        }
        pose = drive(pose, control);
    }
    Ok(())
}
