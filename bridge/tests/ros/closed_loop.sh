#!/usr/bin/env bash
# One closed loop through the bridge, run inside run_in_netns.sh: the daemon on SCENARIO, the
# bridge on its prefix with the map, and the rclpy robot simulator in the foreground. The
# daemon and the bridge are stopped (SIGINT, then SIGKILL) when the simulator ends; the status
# is the simulator's (robot_sim.py: 0 goal, 1 contact, 2 timeout).
#
# Usage: closed_loop.sh CLDNAV BRIDGE PYTHON SCENARIO PREFIX WORLD MAP RESULT LOGDIR [BRIDGE ARGS...]
set -euo pipefail
[[ $# -ge 9 ]] || { echo "usage: closed_loop.sh CLDNAV BRIDGE PYTHON SCENARIO PREFIX WORLD MAP RESULT LOGDIR [BRIDGE ARGS...]" >&2; exit 125; }
cldnav=$1 bridge=$2 python=$3 scenario=$4 prefix=$5 world=$6 map=$7 result=$8 logs=$9
shift 9
here=$(cd "$(dirname "$0")" && pwd)
pids=()
stop() {
    for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
    for _ in $(seq 50); do
        alive=0
        for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
        [[ $alive -eq 0 ]] && return
        sleep 0.1
    done
    for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
}
trap stop EXIT
"$cldnav" daemon --scenario "$scenario" --prefix "$prefix" --log-level warn 2>"$logs/daemon.log" &
pids+=($!)
"$bridge" --prefix "$prefix" --map-file "$map" "$@" 2>"$logs/bridge.log" &
pids+=($!)
status=0
"$python" "$here/robot_sim.py" "$world" "$result" 2>"$logs/robot.log" || status=$?
exit $status
