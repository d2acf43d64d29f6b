"""A simulated robot for the bridge's closed-loop test: an rclpy node that drives
a unicycle from /cmd_vel and publishes /odom, /scan and /goal_pose.

Usage: robot_sim.py WORLD.json RESULT.json [--stamped] [--no-goal]

With --no-goal nothing is published on /goal_pose: the goal reaches the bridge another way
(a FollowPath action client). With --linger S the robot is simulated for S seconds more once it
reached the goal (contacts still end the run), so that the bridge sees it there.

WORLD.json: frame_id, base_frame, laser_frame, table_dt, static (convex
polygons), movers ({"polygons": table of one convex polygon per table_dt,
vertices in the same order; linear in between, the last entry after the end}),
start and goal [x, y, theta], goal_tolerance_m, footprint (convex, body frame),
lidar {beams, range_max, range_sigma, rate_hz}, odom_rate_hz, timeout_s,
cmd_timeout_s. Units: metres, radians, seconds.

Sim time is time.monotonic() since the loop started; the robot advances in
exact 10 ms unicycle steps with the newest command (zero once it is older than
cmd_timeout_s), and each step checks the footprint against every polygon.

RESULT.json is written on every exit once the world is loaded and the node is
up (atomically: a reader never sees half of it); min_clearance_m is null only
when the world has no obstacle at all. Exit status:
  0  goal reached without contact    1  contact
  2  timeout_s passed                3  SIGINT / SIGTERM
  4  error (bad arguments or world, or an exception; details on stderr)

QoS: /odom and /scan reliable, volatile, depth 10 (they match reliable and
best-effort subscribers); /cmd_vel best effort (matches either publisher);
/goal_pose reliable, transient local, depth 1 (matches every subscriber and
reaches a late one).
"""

import array
import json
import math
import os
import signal
import sys
import time
import traceback
from dataclasses import dataclass

os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from sensor_msgs.msg import LaserScan  # noqa: E402
from script_io import ArgumentParser, write_result  # noqa: E402

STEP_S = 0.01
GOAL_REPUBLISH_S = 2.0
GOAL_PUBLISH_MAX = 10
GOAL_SUBSCRIBER_WAIT_S = 10.0  # then the goal is published unmatched, and again every 2 s
PROGRESS_S = 1.0
RANGE_MIN = 0.05

EXIT_REACHED, EXIT_CONTACT, EXIT_TIMEOUT, EXIT_SIGNAL, EXIT_ERROR = 0, 1, 2, 3, 4
OUTCOMES = {EXIT_REACHED: "goal reached", EXIT_CONTACT: "contact", EXIT_TIMEOUT: "timeout",
            EXIT_SIGNAL: "stopped by signal", EXIT_ERROR: "error"}


# --- world -------------------------------------------------------------------

@dataclass
class World:
    frame_id: str
    base_frame: str
    laser_frame: str
    table_dt: float
    static: list          # of (n, 2) arrays
    movers: list          # of (k, n, 2) arrays: the table of one mover
    start: tuple
    goal: tuple
    goal_tolerance_m: float
    footprint: np.ndarray
    beams: int
    range_max: float
    range_sigma: float
    scan_rate_hz: float
    odom_rate_hz: float
    timeout_s: float
    cmd_timeout_s: float


class WorldError(Exception):
    pass


def convex_polygon(points, what):
    """points as an (n, 2) array, checked convex (either winding)."""
    poly = np.asarray(points, dtype=float)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
        raise WorldError(f"{what}: a polygon needs at least 3 [x, y] vertices")
    e = np.roll(poly, -1, axis=0) - poly
    e_next = np.roll(e, -1, axis=0)
    turns = e[:, 0] * e_next[:, 1] - e[:, 1] * e_next[:, 0]
    if not (np.all(turns >= -1e-12) or np.all(turns <= 1e-12)):
        raise WorldError(f"{what}: polygon is not convex")
    return poly


def positive(value, what):
    if not value > 0:
        raise WorldError(f"{what} must be positive, got {value}")
    return value


def pose3(value, what):
    if len(value) != 3:
        raise WorldError(f"{what}: expected [x, y, theta]")
    return tuple(map(float, value))


def mover_table(mover, i):
    table = [convex_polygon(p, f"movers[{i}].polygons[{k}]")
             for k, p in enumerate(mover["polygons"])]
    if not table or len({len(p) for p in table}) != 1:
        raise WorldError(f"movers[{i}]: needs polygons, all with the same vertex count")
    return np.stack(table)


def load_world(path):
    with open(path) as f:
        w = json.load(f)
    try:
        lidar = w["lidar"]
        return World(
            frame_id=w["frame_id"], base_frame=w["base_frame"], laser_frame=w["laser_frame"],
            table_dt=positive(float(w["table_dt"]), "table_dt"),
            static=[convex_polygon(p, f"static[{i}]") for i, p in enumerate(w["static"])],
            movers=[mover_table(m, i) for i, m in enumerate(w["movers"])],
            start=pose3(w["start"], "start"), goal=pose3(w["goal"], "goal"),
            goal_tolerance_m=float(w["goal_tolerance_m"]),
            footprint=convex_polygon(w["footprint"], "footprint"),
            beams=positive(int(lidar["beams"]), "lidar.beams"),
            range_max=positive(float(lidar["range_max"]), "lidar.range_max"),
            range_sigma=float(lidar["range_sigma"]),
            scan_rate_hz=positive(float(lidar["rate_hz"]), "lidar.rate_hz"),
            odom_rate_hz=positive(float(w["odom_rate_hz"]), "odom_rate_hz"),
            timeout_s=float(w["timeout_s"]),
            cmd_timeout_s=float(w["cmd_timeout_s"]),
        )
    except KeyError as err:
        raise WorldError(f"missing key {err}") from None


def mover_polygon(table, t, dt):
    """The mover's polygon at sim time t: linear between table samples."""
    f = t / dt
    k = int(f)
    if k >= len(table) - 1:
        return table[-1]
    a = f - k
    return (1.0 - a) * table[k] + a * table[k + 1]


# --- geometry ----------------------------------------------------------------

def transform(poly, pose):
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    return poly @ np.array([[c, s], [-s, c]]) + (x, y)


def edges_of(polys):
    """All edges of the polygons as (start, end) arrays, each (m, 2)."""
    if not polys:
        return np.empty((0, 2)), np.empty((0, 2))
    starts = np.concatenate(polys)
    ends = np.concatenate([np.roll(p, -1, axis=0) for p in polys])
    return starts, ends


def ray_cast(origin, angles, starts, ends, range_max):
    """Distance along each ray to the nearest edge, inf where none is within range_max."""
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)[:, None, :]   # (beams, 1, 2)
    e = (ends - starts)[None, :, :]                                       # (1, edges, 2)
    ap = (starts - origin)[None, :, :]
    denom = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]                 # (beams, edges)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ap[..., 0] * e[..., 1] - ap[..., 1] * e[..., 0]) / denom
        s = (ap[..., 0] * d[..., 1] - ap[..., 1] * d[..., 0]) / denom
    hit = (np.abs(denom) > 1e-12) & (t >= 0.0) & (s >= 0.0) & (s <= 1.0)
    r = np.where(hit, t, np.inf).min(axis=1)
    r[r > range_max] = np.inf
    return r


def edge_normals(poly):
    e = np.roll(poly, -1, axis=0) - poly
    return np.stack([-e[:, 1], e[:, 0]], axis=1)


def convex_intersect(p, q):
    """Separating axis test; touching counts as intersecting."""
    axes = np.concatenate([edge_normals(p), edge_normals(q)])
    pp, qq = p @ axes.T, q @ axes.T
    separated = (pp.max(axis=0) < qq.min(axis=0)) | (qq.max(axis=0) < pp.min(axis=0))
    return not separated.any()


def points_to_segments(points, starts, ends):
    """Smallest distance from any point to any segment."""
    e = ends - starts                                                     # (m, 2)
    rel = points[:, None, :] - starts[None, :, :]                         # (n, m, 2)
    along = np.clip((rel * e).sum(axis=2) / np.maximum((e * e).sum(axis=1), 1e-300), 0.0, 1.0)
    closest = starts[None, :, :] + along[..., None] * e[None, :, :]
    return float(np.sqrt(((points[:, None, :] - closest) ** 2).sum(axis=2)).min())


def convex_distance(p, q):
    """Distance between two disjoint convex polygons (reached at a vertex of one)."""
    p_next, q_next = np.roll(p, -1, axis=0), np.roll(q, -1, axis=0)
    return min(points_to_segments(p, q, q_next), points_to_segments(q, p, p_next))


def integrate(pose, v, w, dt):
    """Exact unicycle motion under constant (v, w) for dt: an arc, or a line when w ~ 0."""
    x, y, th = pose
    if abs(w) < 1e-9:
        return x + v * dt * math.cos(th), y + v * dt * math.sin(th), th
    th2 = th + w * dt
    x2 = x + v / w * (math.sin(th2) - math.sin(th))
    y2 = y - v / w * (math.cos(th2) - math.cos(th))
    return x2, y2, math.atan2(math.sin(th2), math.cos(th2))


# --- the node ----------------------------------------------------------------

class RobotSim:
    """The simulated robot's state and its ROS endpoints."""

    def __init__(self, world, stamped):
        self.world = world
        self.node = rclpy.create_node("cldnav_test_robot")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.rng = np.random.default_rng(0)  # fixed, so that a run's noise is the same every time
        self.static_edges = edges_of(world.static)
        inc = 2.0 * math.pi / world.beams
        self.beam_angles = -math.pi + inc * np.arange(world.beams)

        self.pose = world.start
        self.steps = 0           # self.pose is at sim time steps * STEP_S
        self.applied = (0.0, 0.0)  # (v, w) of the last step
        self.cmd = (0.0, 0.0)    # newest command (v, w) and its arrival, sim time
        self.cmd_at = None
        self.cmd_count = 0
        self.first_cmd_s = None
        self.moved_cmd_seen = False
        self.goal_publishes = 0
        self.scans = 0
        self.odoms = 0
        self.contact_time_s = None
        self.clearance = math.inf
        self.min_clearance = math.inf
        self.t0 = None

        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                                 durability=DurabilityPolicy.VOLATILE)
        self.odom_pub = self.node.create_publisher(Odometry, "/odom", reliable)
        self.scan_pub = self.node.create_publisher(LaserScan, "/scan", reliable)
        self.goal_pub = self.node.create_publisher(PoseStamped, "/goal_pose", latched)
        cmd_type, on_cmd = (TwistStamped, self.on_cmd_stamped) if stamped else (Twist, self.on_cmd)
        self.node.create_subscription(cmd_type, "/cmd_vel", on_cmd, best_effort)

    def start_clock(self):
        self.t0 = time.monotonic()

    def now(self):
        return time.monotonic() - self.t0

    @property
    def t(self):
        return self.steps * STEP_S

    # commands

    def on_cmd_stamped(self, msg):
        self.on_cmd(msg.twist)

    def on_cmd(self, twist):
        t = self.now()
        self.cmd = (twist.linear.x, twist.angular.z)
        self.cmd_at = t
        self.cmd_count += 1
        if self.first_cmd_s is None:
            self.first_cmd_s = t
        if self.cmd != (0.0, 0.0):
            self.moved_cmd_seen = True

    def command_at(self, t):
        if self.cmd_at is None or t - self.cmd_at > self.world.cmd_timeout_s:
            return 0.0, 0.0
        return self.cmd

    # physics

    def movers_at(self, t):
        return [mover_polygon(table, t, self.world.table_dt) for table in self.world.movers]

    def step(self):
        """One 10 ms step, then the contact check at the new pose. True on contact."""
        self.applied = self.command_at(self.t)
        self.pose = integrate(self.pose, *self.applied, STEP_S)
        self.steps += 1
        return self.check_contact()

    def check_contact(self):
        """Footprint against every polygon at the current pose and time. True on contact."""
        body = transform(self.world.footprint, self.pose)
        self.clearance = math.inf
        for poly in self.world.static + self.movers_at(self.t):
            if convex_intersect(body, poly):
                self.clearance = 0.0
                break
            self.clearance = min(self.clearance, convex_distance(body, poly))
        self.min_clearance = min(self.min_clearance, self.clearance)
        if self.clearance == 0.0:
            self.contact_time_s = self.t
            return True
        return False

    def goal_reached(self):
        gx, gy, _ = self.world.goal
        return math.hypot(self.pose[0] - gx, self.pose[1] - gy) <= self.world.goal_tolerance_m

    # publishing

    def stamp(self):
        return self.node.get_clock().now().to_msg()

    def publish_odom(self):
        x, y, th = self.pose
        v, w = self.applied
        msg = Odometry()
        msg.header.stamp = self.stamp()
        msg.header.frame_id = self.world.frame_id
        msg.child_frame_id = self.world.base_frame
        msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
        msg.pose.pose.orientation.z = math.sin(th / 2)
        msg.pose.pose.orientation.w = math.cos(th / 2)
        msg.twist.twist.linear.x, msg.twist.twist.angular.z = v, w
        self.odom_pub.publish(msg)
        self.odoms += 1

    def scan_ranges(self):
        m_starts, m_ends = edges_of(self.movers_at(self.t))
        starts = np.concatenate([self.static_edges[0], m_starts])
        ends = np.concatenate([self.static_edges[1], m_ends])
        x, y, th = self.pose
        r = ray_cast(np.array([x, y]), self.beam_angles + th, starts, ends, self.world.range_max)
        finite = np.isfinite(r)
        r[finite] += self.rng.normal(0.0, self.world.range_sigma, finite.sum())
        return r

    def publish_scan(self):
        msg = LaserScan()
        msg.header.stamp = self.stamp()
        msg.header.frame_id = self.world.laser_frame
        inc = 2.0 * math.pi / self.world.beams
        msg.angle_min, msg.angle_max, msg.angle_increment = -math.pi, math.pi - inc, inc
        msg.time_increment = 0.0
        msg.scan_time = 1.0 / self.world.scan_rate_hz
        msg.range_min, msg.range_max = RANGE_MIN, self.world.range_max
        msg.ranges = array.array("f", self.scan_ranges().astype(np.float32).tobytes())
        self.scan_pub.publish(msg)
        self.scans += 1

    def publish_goal(self):
        gx, gy, gth = self.world.goal
        msg = PoseStamped()
        msg.header.stamp = self.stamp()
        msg.header.frame_id = self.world.frame_id
        msg.pose.position.x, msg.pose.position.y = gx, gy
        msg.pose.orientation.z, msg.pose.orientation.w = math.sin(gth / 2), math.cos(gth / 2)
        self.goal_pub.publish(msg)
        self.goal_publishes += 1

    def goal_subscribed(self):
        """A subscriber matched to /goal_pose (QoS-compatible and discovered)."""
        return self.goal_pub.get_subscription_count() > 0

    # reporting

    def progress(self):
        x, y, th = self.pose
        v, w = self.applied
        print(f"t={self.t:6.2f} pose=({x:6.3f},{y:6.3f},{th:6.3f}) v={v:5.2f} w={w:5.2f} "
              f"clearance={self.clearance:.3f} cmds={self.cmd_count}", file=sys.stderr, flush=True)

    def result(self, reached):
        return {
            "reached": reached, "contact": self.contact_time_s is not None,
            "contact_time_s": self.contact_time_s, "time_s": self.t,
            "min_clearance_m": self.min_clearance if math.isfinite(self.min_clearance) else None,
            "final_pose": list(self.pose), "cmd_count": self.cmd_count,
            "first_cmd_s": self.first_cmd_s, "goal_publishes": self.goal_publishes,
            "scans": self.scans, "odoms": self.odoms,
        }

    def close(self):
        self.executor.remove_node(self.node)
        self.node.destroy_node()


# --- the loop ----------------------------------------------------------------

class Periodic:
    """A deadline on the sim clock that moves on by its period each time it is due."""

    def __init__(self, period):
        self.period = period
        self.next = 0.0

    def due(self, t):
        if t < self.next:
            return False
        self.next = max(self.next + self.period, t)  # after a stall: no burst of catch-up runs
        return True


class GoalPublisher:
    """The goal: once a subscriber is matched (or after a bounded wait), then every
    GOAL_REPUBLISH_S while no nonzero command has come, at most GOAL_PUBLISH_MAX times."""

    def __init__(self, sim):
        self.sim = sim
        self.next = None

    def poll(self, t):
        sim = self.sim
        if sim.goal_publishes >= GOAL_PUBLISH_MAX or (sim.goal_publishes and sim.moved_cmd_seen):
            return
        if self.next is None:
            if not sim.goal_subscribed() and t < GOAL_SUBSCRIBER_WAIT_S:
                return
            what = "matched" if sim.goal_subscribed() else "not matched, publishing anyway"
            print(f"robot_sim: /goal_pose subscriber {what} at t={t:.3f} s",
                  file=sys.stderr, flush=True)
            self.next = t
        if t >= self.next:
            sim.publish_goal()
            self.next = t + GOAL_REPUBLISH_S


def run(sim, stop, send_goal=True, linger_s=0.0):
    """Steps, publishes and spins until the goal (then linger_s more), a contact, timeout_s or
    stop[0]."""
    w = sim.world
    odom = Periodic(1.0 / w.odom_rate_hz)
    scan = Periodic(1.0 / w.scan_rate_hz)
    progress = Periodic(PROGRESS_S)
    goal = GoalPublisher(sim)
    reached_at = None
    sim.start_clock()
    if sim.check_contact():
        return False, EXIT_CONTACT
    while not stop[0]:
        now = sim.now()
        while sim.t + STEP_S <= now:
            if sim.step():
                return False, EXIT_CONTACT
            if reached_at is None and sim.goal_reached():
                reached_at = sim.t
            if reached_at is not None and sim.t >= reached_at + linger_s:
                return True, EXIT_REACHED
            if sim.t >= w.timeout_s:
                return False, EXIT_TIMEOUT
        if odom.due(now):
            sim.publish_odom()
        if scan.due(now):
            sim.publish_scan()
        if progress.due(now):
            sim.progress()
        if send_goal:
            goal.poll(now)
        wake = min(odom.next, scan.next, sim.t + STEP_S)
        sim.executor.spin_once(timeout_sec=max(0.0, min(wake - sim.now(), STEP_S)))
    return False, EXIT_SIGNAL


def main():
    parser = ArgumentParser(prog="robot_sim", description=__doc__.split("\n\n")[0])
    parser.add_argument("world")
    parser.add_argument("result")
    parser.add_argument("--stamped", action="store_true",
                        help="/cmd_vel is geometry_msgs/TwistStamped")
    parser.add_argument("--no-goal", action="store_true",
                        help="publish nothing on /goal_pose")
    parser.add_argument("--linger", type=float, default=0.0, metavar="S",
                        help="seconds simulated on after the goal is reached")
    args = parser.parse_args()
    try:
        world = load_world(args.world)
    except (OSError, ValueError, TypeError, WorldError) as err:
        print(f"robot_sim: bad world {args.world}: {err}", file=sys.stderr)
        return EXIT_ERROR

    stop = [False]

    def on_signal(signum, _frame):
        stop[0] = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    sim = None
    reached, code = False, EXIT_ERROR
    try:
        # No rcl log files: nothing under ~/.ros, and no need for HOME or ROS_LOG_DIR.
        rclpy.init(args=["--ros-args", "--disable-external-lib-logs"],
                   signal_handler_options=SignalHandlerOptions.NO)
        sim = RobotSim(world, args.stamped)
        reached, code = run(sim, stop, send_goal=not args.no_goal, linger_s=args.linger)
    except Exception:
        traceback.print_exc()
    finally:
        if sim is not None:
            write_result(args.result, sim.result(reached))
            sim.close()
            print(f"robot_sim: {OUTCOMES[code]} at t={sim.t:.2f} s, "
                  f"min clearance {sim.min_clearance:.3f} m", file=sys.stderr, flush=True)
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
