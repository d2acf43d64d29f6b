//! `cldnav-ros2`: the ROS 2 bridge of a running cldnav daemon (see the README's ROS 2 section).
//! Every flag is also a ROS parameter of the same name (`--frame-id` is `frame_id`).

use anyhow::Context as _;
use clap::Parser;
use cldnav_bridge::settings::footprint;
use cldnav_bridge::Settings;

/// Drive a ROS 2 robot with the cldnav daemon: odometry, scans, goals and paths in; cmd_vel,
/// the local plan, markers and diagnostics out; Nav2's FollowPath served.
#[derive(Parser)]
#[command(name = "cldnav-ros2", version)]
struct Args {
    /// The daemon's iceoryx2 service prefix.
    #[arg(long)]
    prefix: Option<String>,
    /// The ROS node's name.
    #[arg(long)]
    node_name: Option<String>,
    /// The DDS domain (default: ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    domain_id: Option<u16>,
    /// The fixed frame of every pose, path and obstacle.
    #[arg(long)]
    frame_id: Option<String>,
    /// The robot's body frame (odometry's child_frame_id).
    #[arg(long)]
    base_frame: Option<String>,
    /// The laser's frame (the scans' frame_id).
    #[arg(long)]
    laser_frame: Option<String>,
    /// The laser's pose on the robot: x,y,yaw (metres, radians).
    #[arg(long, value_delimiter = ',', num_args = 3)]
    laser_pose: Option<Vec<f64>>,
    /// Odometry topic.
    #[arg(long)]
    odom_topic: Option<String>,
    /// Laser scan topic.
    #[arg(long)]
    scan_topic: Option<String>,
    /// Goal topic (RViz's goal tool).
    #[arg(long)]
    goal_topic: Option<String>,
    /// Route topic (a global planner's path).
    #[arg(long)]
    path_topic: Option<String>,
    /// Tracked obstacles topic (costmap_converter_msgs/ObstacleArrayMsg).
    #[arg(long)]
    obstacles_topic: Option<String>,
    /// cmd_vel topic.
    #[arg(long)]
    cmd_vel_topic: Option<String>,
    /// Local plan topic.
    #[arg(long)]
    local_plan_topic: Option<String>,
    /// Markers topic.
    #[arg(long)]
    markers_topic: Option<String>,
    /// Diagnostics topic.
    #[arg(long)]
    diagnostics_topic: Option<String>,
    /// FollowPath action name.
    #[arg(long)]
    follow_path_action: Option<String>,
    /// Publish geometry_msgs/TwistStamped on cmd_vel (default: Twist).
    #[arg(long)]
    cmd_vel_stamped: bool,
    /// cmd_vel rate, Hz.
    #[arg(long)]
    cmd_rate_hz: Option<f64>,
    /// Replan rate, Hz.
    #[arg(long)]
    replan_rate_hz: Option<f64>,
    /// The daemon's plan step T0, seconds (its scenario's step_s).
    #[arg(long)]
    plan_step_s: Option<f64>,
    /// Zero cmd_vel without a new plan for this long, seconds.
    #[arg(long)]
    plan_timeout_s: Option<f64>,
    /// Zero cmd_vel without odometry for this long, seconds.
    #[arg(long)]
    odom_timeout_s: Option<f64>,
    /// Follow a Stalled plan for this long, then hold, seconds.
    #[arg(long)]
    stalled_grace_s: Option<f64>,
    /// A FollowPath goal whose robot is held this long is aborted, seconds.
    #[arg(long)]
    abort_after_s: Option<f64>,
    /// Known static obstacles (JSON: {"frame_id": ..., "polygons": [[[x, y], ...], ...]}).
    #[arg(long)]
    map_file: Option<String>,
    /// The laser's range noise (one sigma), metres.
    #[arg(long)]
    range_sigma: Option<f64>,
    /// The robot's outline for the markers: x0,y0,x1,y1,... (body frame).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    footprint: Option<Vec<f64>>,
    /// Switch the daemon to a scheme: pmm-commu, obca, rda, rda-commu, cld.
    #[arg(long)]
    scheme: Option<String>,
    /// Log filter (tracing's env-filter syntax; DDS's own chatter is kept at warn).
    #[arg(long, default_value = "info,rustdds=warn,ros2_client=warn")]
    log_level: String,
}

fn set<T>(field: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *field = v;
    }
}

fn settings(a: Args) -> anyhow::Result<Settings> {
    let mut s = Settings::default();
    if let Some(id) = std::env::var("ROS_DOMAIN_ID").ok().filter(|v| !v.is_empty()) {
        s.domain_id = id.parse().with_context(|| format!("ROS_DOMAIN_ID `{id}` is not a domain number"))?;
    }
    set(&mut s.prefix, a.prefix);
    set(&mut s.node_name, a.node_name);
    set(&mut s.domain_id, a.domain_id);
    set(&mut s.frame_id, a.frame_id);
    set(&mut s.base_frame, a.base_frame);
    set(&mut s.laser_frame, a.laser_frame);
    if let Some(p) = a.laser_pose {
        s.laser_pose = p.as_slice().try_into().context("--laser-pose takes x,y,yaw")?;
    }
    let t = &mut s.topics;
    for (field, value) in [
        (&mut t.odom, a.odom_topic),
        (&mut t.scan, a.scan_topic),
        (&mut t.goal, a.goal_topic),
        (&mut t.path, a.path_topic),
        (&mut t.obstacles, a.obstacles_topic),
        (&mut t.cmd_vel, a.cmd_vel_topic),
        (&mut t.local_plan, a.local_plan_topic),
        (&mut t.markers, a.markers_topic),
        (&mut t.diagnostics, a.diagnostics_topic),
        (&mut t.follow_path, a.follow_path_action),
    ] {
        set(field, value);
    }
    s.cmd_vel_stamped |= a.cmd_vel_stamped;
    for (field, value) in [
        (&mut s.cmd_rate_hz, a.cmd_rate_hz),
        (&mut s.replan_rate_hz, a.replan_rate_hz),
        (&mut s.plan_step_s, a.plan_step_s),
        (&mut s.plan_timeout_s, a.plan_timeout_s),
        (&mut s.odom_timeout_s, a.odom_timeout_s),
        (&mut s.stalled_grace_s, a.stalled_grace_s),
        (&mut s.abort_after_s, a.abort_after_s),
        (&mut s.range_sigma, a.range_sigma),
    ] {
        set(field, value);
    }
    set(&mut s.map_file, a.map_file);
    set(&mut s.scheme, a.scheme);
    if let Some(f) = a.footprint {
        s.footprint = footprint(&f).map_err(|why| anyhow::anyhow!("--footprint: {why}"))?;
    }
    s.validate()?;
    Ok(s)
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let filter = tracing_subscriber::EnvFilter::try_new(&args.log_level).context("--log-level")?;
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(ansi).init();
    let mut bridge = cldnav_bridge::start(settings(args)?)?;
    bridge.run()?;
    Ok(())
}
