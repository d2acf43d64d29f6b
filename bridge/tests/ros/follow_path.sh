#!/usr/bin/env bash
# FollowPath from the Rust action client (examples/follow_path.rs) while the rclpy robot
# simulator drives without a goal of its own; run by with_bridge.sh. Three goals, one after the
# other: a path ending inside an obstacle (BAD), the path to the goal (GOOD) canceled after 2 s,
# and GOOD again. Each result goes to LOGDIR/fp-{bad,cancel,good}.json. The status is the
# simulator's (0: goal reached, no contact).
#
# Usage: follow_path.sh PYTHON CLIENT WORLD RESULT LOGDIR BAD GOOD
#   BAD, GOOD: x0,y0,x1,y1,... in the map frame.
set -euo pipefail
[[ $# -eq 7 ]] || { echo "usage: follow_path.sh PYTHON CLIENT WORLD RESULT LOGDIR BAD GOOD" >&2; exit 125; }
python=$1 client=$2 world=$3 result=$4 logs=$5 bad=$6 good=$7
here=$(cd "$(dirname "$0")" && pwd)
"$python" "$here/robot_sim.py" --no-goal --linger 3 "$world" "$result" 2>"$logs/robot.log" &
sim=$!
trap 'kill -INT $sim 2>/dev/null || true' EXIT
"$client" --path "$bad" --timeout 30 >"$logs/fp-bad.json" 2>"$logs/fp-bad.log" || true
"$client" --path "$good" --cancel-after 2 --timeout 30 >"$logs/fp-cancel.json" 2>"$logs/fp-cancel.log" || true
"$client" --path "$good" --timeout 100 >"$logs/fp-good.json" 2>"$logs/fp-good.log" || true
status=0
wait "$sim" || status=$?
trap - EXIT
exit $status
