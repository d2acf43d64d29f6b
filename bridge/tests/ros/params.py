"""The bridge's parameters through the ROS 2 parameter services, from an rclpy node of its own:
list, get and set them as any ROS tool would, and check the answers.

Usage: params.py NODE RESULT.json

NODE is the bridge's fully qualified node name (e.g. /cldnav_bridge). The steps, in order:
  1. list_parameters: includes cmd_rate_hz, odom_topic, frame_id, laser_pose, prefix;
  2. get cmd_rate_hz (20.0, a double) and frame_id ("map");
  3. set cmd_rate_hz = 25.0: successful; get it: 25.0;
  4. set odom_topic = "/elsewhere": unsuccessful, the reason says "start only"; get it: "/odom";
  5. set cmd_rate_hz = -1.0 (out of range) and = 5 (an integer, not a double): both
     unsuccessful; get it: still 25.0;
  6. set laser_pose = [0.1, 0.0, 0.0]: successful; get it: that array.
A step whose call has no answer within CALL_TIMEOUT_S fails (the rest still run).

Each step prints one line to stderr. RESULT.json is written on every exit once the node is up
(atomically: a reader never sees half of it): the node, services_ready_s (seconds from the
node's creation until every parameter service of NODE was matched; null if they never were),
steps [{name, expected, got, ok}], ok and outcome. Exit status:
  0  every step as expected          1  a step not as expected
  2  the services not found within SERVICE_WAIT_S
  3  SIGINT / SIGTERM                4  error (bad arguments or an exception; details on stderr)

rclpy's AsyncParameterClient with its default QoS (services default: reliable, volatile,
depth 10); the parameter values go as typed rcl_interfaces/ParameterValue, so the integer of
step 5 is sent as PARAMETER_INTEGER.
"""

import json
import os
import signal
import sys
import time
import traceback

os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")

import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter, parameter_value_to_python  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from script_io import ArgumentParser, write_result  # noqa: E402

SERVICE_WAIT_S = 20.0
CALL_TIMEOUT_S = 5.0
SPIN_S = 0.05  # the longest a signal waits to be noticed

LISTED = ["cmd_rate_hz", "odom_topic", "frame_id", "laser_pose", "prefix"]

EXIT_OK, EXIT_MISMATCH, EXIT_TIMEOUT, EXIT_SIGNAL, EXIT_ERROR = 0, 1, 2, 3, 4
OUTCOMES = {EXIT_OK: "all as expected", EXIT_MISMATCH: "not as expected",
            EXIT_TIMEOUT: "parameter services not found", EXIT_SIGNAL: "stopped by signal",
            EXIT_ERROR: "error"}

TYPE_NAMES = {t.value: t.name.lower() for t in Parameter.Type}  # 3: "double"


class Stopped(Exception):
    """SIGINT or SIGTERM came."""


class CallTimeout(Exception):
    """A service call had no answer within CALL_TIMEOUT_S."""


class Checker:
    """The rclpy node, the parameter client of NODE and the steps so far."""

    def __init__(self, target, stop):
        self.target = target
        self.stop = stop
        self.node = rclpy.create_node("cldnav_test_params")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.client = AsyncParameterClient(self.node, target)
        self.t0 = time.monotonic()
        self.services_ready_s = None
        self.steps = []

    def close(self):
        self.executor.remove_node(self.node)
        self.node.destroy_node()

    def check_stop(self):
        if self.stop[0]:
            raise Stopped()

    def wait_for_services(self):
        """True once every parameter service of the target is matched, within SERVICE_WAIT_S."""
        deadline = self.t0 + SERVICE_WAIT_S
        while not self.client.services_are_ready():
            self.check_stop()
            if time.monotonic() >= deadline:
                return False
            self.executor.spin_once(timeout_sec=SPIN_S)
        self.services_ready_s = time.monotonic() - self.t0
        return True

    def call(self, future):
        """The response of a call's future, spinning at most CALL_TIMEOUT_S for it."""
        deadline = time.monotonic() + CALL_TIMEOUT_S
        while not future.done():
            self.check_stop()
            left = deadline - time.monotonic()
            if left <= 0.0:
                future.cancel()
                raise CallTimeout(f"no answer within {CALL_TIMEOUT_S:g} s")
            self.executor.spin_once(timeout_sec=min(left, SPIN_S))
        return future.result()

    # the calls, each with its answer as plain JSON values

    def list_names(self):
        return sorted(self.call(self.client.list_parameters()).result.names)

    def get(self, name):
        """{"type": ..., "value": ...} of one parameter (type "not_set" if unknown)."""
        values = self.call(self.client.get_parameters([name])).values
        if len(values) != 1:
            raise RuntimeError(f"get_parameters [{name}]: {len(values)} values in the answer")
        v = values[0]
        return {"type": TYPE_NAMES.get(v.type, v.type), "value": parameter_value_to_python(v)}

    def set(self, name, type_, value):
        """{"successful": ..., "reason": ...} of setting one parameter."""
        results = self.call(self.client.set_parameters([Parameter(name, type_, value)])).results
        if len(results) != 1:
            raise RuntimeError(f"set_parameters [{name}]: {len(results)} results in the answer")
        return {"successful": bool(results[0].successful), "reason": results[0].reason}

    # the steps

    def step(self, name, expected, call, ok):
        """Runs call() (its answer is `got`), judges it with ok(got), records and prints it."""
        self.check_stop()
        start = time.monotonic()
        try:
            got, passed = call(), None
        except CallTimeout as err:
            got, passed = {"error": str(err)}, False
        if passed is None:
            passed = bool(ok(got))
        elapsed = time.monotonic() - start
        self.steps.append({"name": name, "expected": expected, "got": got, "ok": passed,
                           "call_s": round(elapsed, 4)})
        print(f"params: {'ok  ' if passed else 'FAIL'} {name}: got {json.dumps(got)}"
              f"{'' if passed else f', expected {json.dumps(expected)}'} ({elapsed:.3f} s)",
              file=sys.stderr, flush=True)

    def get_step(self, name, type_name, value):
        expected = {"type": type_name, "value": value}
        self.step(f"get {name}", expected, lambda: self.get(name), lambda got: got == expected)

    def set_step(self, name, type_, value, successful, reason_contains=None):
        expected = {"successful": successful}
        if reason_contains is not None:
            expected["reason_contains"] = reason_contains

        def ok(got):
            return got["successful"] == successful and (
                reason_contains is None or reason_contains in got["reason"])

        label = f"{TYPE_NAMES[type_]} {json.dumps(value)}"
        self.step(f"set {name} = {label}", expected, lambda: self.set(name, type_, value), ok)

    def run(self):
        double, string, doubles, integer = (Parameter.Type.DOUBLE, Parameter.Type.STRING,
                                            Parameter.Type.DOUBLE_ARRAY, Parameter.Type.INTEGER)
        self.step("list_parameters", {"includes": LISTED}, self.list_names,
                  lambda got: all(n in got for n in LISTED))
        self.get_step("cmd_rate_hz", "double", 20.0)
        self.get_step("frame_id", "string", "map")
        self.set_step("cmd_rate_hz", double, 25.0, True)
        self.get_step("cmd_rate_hz", "double", 25.0)
        self.set_step("odom_topic", string, "/elsewhere", False, "start only")
        self.get_step("odom_topic", "string", "/odom")
        self.set_step("cmd_rate_hz", double, -1.0, False)
        self.set_step("cmd_rate_hz", integer, 5, False)
        self.get_step("cmd_rate_hz", "double", 25.0)
        self.set_step("laser_pose", doubles, [0.1, 0.0, 0.0], True)
        self.get_step("laser_pose", "double_array", [0.1, 0.0, 0.0])
        return EXIT_OK if all(s["ok"] for s in self.steps) else EXIT_MISMATCH

    def result(self, code):
        ready = self.services_ready_s
        return {"node": self.target,
                "services_ready_s": None if ready is None else round(ready, 4),
                "steps": self.steps, "ok": code == EXIT_OK, "outcome": OUTCOMES[code]}


def main():
    parser = ArgumentParser(prog="params", description=__doc__.split("\n\n")[0])
    parser.add_argument("node", help="the bridge's node name, e.g. /cldnav_bridge")
    parser.add_argument("result", help="where to write RESULT.json")
    args = parser.parse_args()

    stop = [False]

    def on_signal(signum, _frame):
        stop[0] = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    checker = None
    code = EXIT_ERROR
    try:
        # No rcl log files: nothing under ~/.ros, and no need for HOME or ROS_LOG_DIR.
        rclpy.init(args=["--ros-args", "--disable-external-lib-logs"],
                   signal_handler_options=SignalHandlerOptions.NO)
        checker = Checker(args.node, stop)
        if not checker.wait_for_services():
            code = EXIT_TIMEOUT
        else:
            print(f"params: parameter services of {args.node} ready after "
                  f"{checker.services_ready_s:.3f} s", file=sys.stderr, flush=True)
            code = checker.run()
    except Stopped:
        code = EXIT_SIGNAL
    except Exception:
        traceback.print_exc()
    finally:
        if checker is not None:
            try:
                write_result(args.result, checker.result(code))
            except OSError as err:
                print(f"params: cannot write {args.result}: {err}", file=sys.stderr)
                code = EXIT_ERROR
            checker.close()
        passed = sum(s["ok"] for s in checker.steps) if checker is not None else 0
        total = len(checker.steps) if checker is not None else 0
        print(f"params: {OUTCOMES[code]} ({passed}/{total} steps as expected)",
              file=sys.stderr, flush=True)
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
