//! A Nav2-style FollowPath client: sends a path to the bridge's `follow_path` action, prints its
//! feedback, and prints the result as JSON (what a behaviour tree's FollowPath node gets).
//!
//! ```text
//! cargo run -p cldnav-bridge --example follow_path -- --path 1,5,10,5,19,5 [--cancel-after 2]
//! ```
//!
//! Exit status: 0 with a result (whatever its code), 1 when none came within `--timeout`.

use std::future::Future;
use std::pin::pin;
use std::task::{Context as TaskContext, Poll};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Parser;
use cldnav_bridge::msg::geometry_msgs::{Pose, PoseStamped, Quaternion};
use cldnav_bridge::msg::nav2_msgs::{FollowPathFeedback, FollowPathGoal, FollowPathResult};
use cldnav_bridge::msg::nav_msgs::Path;
use cldnav_bridge::msg::std_msgs::Header;
use cldnav_bridge::ros_name;
use ros2_client::action::{ActionClient, ActionClientQosPolicies};
use ros2_client::qos::{Durability, History};
use ros2_client::{ActionTypeName, Context as Ros, NodeName, NodeOptions, QosProfile, ServiceMapping};

#[derive(Parser)]
struct Args {
    /// The path's positions: x0,y0,x1,y1,... in the fixed frame.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, required = true)]
    path: Vec<f64>,
    /// The fixed frame.
    #[arg(long, default_value = "map")]
    frame: String,
    /// The action's name.
    #[arg(long, default_value = "/follow_path")]
    action: String,
    /// Cancel the goal this many seconds after it was accepted.
    #[arg(long)]
    cancel_after: Option<f64>,
    /// Give up without a result after this many seconds.
    #[arg(long, default_value_t = 120.0)]
    timeout: f64,
}

type Client = ActionClient<FollowPathGoal, FollowPathResult, FollowPathFeedback>;

fn qos() -> ActionClientQosPolicies {
    let reliable =
        QosProfile::publisher_default().durability(Durability::Volatile).history(History::KeepLast { depth: 10 });
    let status =
        QosProfile::publisher_default().durability(Durability::TransientLocal).history(History::KeepLast { depth: 1 });
    ActionClientQosPolicies {
        goal_service: reliable.clone(),
        result_service: reliable.clone(),
        cancel_service: reliable.clone(),
        feedback_subscription: reliable,
        status_subscription: status,
    }
}

fn goal(args: &Args) -> anyhow::Result<FollowPathGoal> {
    if args.path.len() < 2 || !args.path.len().is_multiple_of(2) {
        bail!("--path takes x0,y0,x1,y1,...");
    }
    let header = Header { frame_id: args.frame.clone(), ..Header::default() };
    let poses = args
        .path
        .chunks_exact(2)
        .map(|c| {
            let mut pose = Pose { orientation: Quaternion::default(), ..Pose::default() };
            (pose.position.x, pose.position.y) = (c[0], c[1]);
            PoseStamped { header: header.clone(), pose }
        })
        .collect();
    Ok(FollowPathGoal { path: Path { header, poses }, controller_id: "FollowPath".into(), ..FollowPathGoal::default() })
}

/// Polls `f` until it is ready or `until` (the spinner thread drives it meanwhile).
fn wait_for<F: Future>(f: F, until: Instant) -> Option<F::Output> {
    let mut f = pin!(f);
    let waker = futures::task::noop_waker();
    let mut cx = TaskContext::from_waker(&waker);
    while Instant::now() < until {
        if let Poll::Ready(v) = f.as_mut().poll(&mut cx) {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// Polls `read` every 10 ms until it gives a value or `until`.
fn poll<T>(until: Instant, mut read: impl FnMut() -> Option<T>) -> Option<T> {
    while Instant::now() < until {
        if let Some(v) = read() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    None
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let goal = goal(&args)?;
    let until = Instant::now() + Duration::from_secs_f64(args.timeout);
    let context = Ros::new().context("DDS")?;
    let node_name = NodeName::new("/", &format!("follow_path_client_{}", std::process::id()))?;
    let mut node = context.new_node(node_name, NodeOptions::new().enable_rosout(false))?;
    let client: Client = node.create_action_client(
        ServiceMapping::Enhanced,
        &ros_name(&args.action)?,
        &ActionTypeName::new("nav2_msgs", "FollowPath"),
        qos(),
    )?;
    let spinner = node.spinner()?;
    std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
    wait_for(client.goal_client().wait_for_service(&node), until).context("no FollowPath server")?;
    wait_for(client.result_client().wait_for_service(&node), until).context("no FollowPath result service")?;
    let (request, goal_id) = client.send_goal(goal).map_err(|e| anyhow::anyhow!("goal not sent: {e}"))?;
    let response =
        poll(until, || client.receive_goal_response(request).ok().flatten()).context("no answer to the goal")?;
    if !response.accepted {
        println!("{}", serde_json::json!({ "accepted": false }));
        return Ok(());
    }
    let accepted_at = Instant::now();
    let result_request = client.request_result(goal_id).map_err(|e| anyhow::anyhow!("result not requested: {e}"))?;
    let mut feedbacks = 0;
    let mut last: Option<FollowPathFeedback> = None;
    let mut cancel = args.cancel_after.map(|s| accepted_at + Duration::from_secs_f64(s));
    let result = poll(until, || {
        while let Ok(Some(f)) = client.receive_feedback(goal_id) {
            feedbacks += 1;
            last = Some(f);
        }
        if cancel.is_some_and(|at| Instant::now() >= at) {
            cancel = None;
            eprintln!("canceling");
            let _ = client.cancel_goal(goal_id);
        }
        client.receive_result(result_request).ok().flatten()
    });
    let Some((status, result)) = result else {
        eprintln!("no result within {} s", args.timeout);
        std::process::exit(1);
    };
    let out = serde_json::json!({
        "accepted": true,
        "status": format!("{status:?}"),
        "error_code": result.error_code,
        "error_msg": result.error_msg,
        "feedbacks": feedbacks,
        "last_distance_to_goal": last.map(|f| f.distance_to_goal),
        "seconds": accepted_at.elapsed().as_secs_f64(),
    });
    println!("{out}");
    Ok(())
}
