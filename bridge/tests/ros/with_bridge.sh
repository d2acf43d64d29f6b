#!/usr/bin/env bash
# Runs CMD with a cldnav daemon and the bridge behind it, inside run_in_netns.sh: the daemon on
# SCENARIO under PREFIX, the bridge on that prefix (with the map file MAP, or none for "-"),
# then CMD in the foreground. Both are stopped (SIGINT, then SIGKILL after 5 s) when CMD ends;
# the status is CMD's. Logs: LOGDIR/daemon.log, LOGDIR/bridge.log; the daemon's solves, for a
# failure's post-mortem: LOGDIR/trace.mcap (`cldnav trace summary`, `cldnav trace export`).
#
# Usage: with_bridge.sh CLDNAV BRIDGE SCENARIO PREFIX MAP LOGDIR CMD [ARGS...]
set -euo pipefail
[[ $# -ge 7 ]] || { echo "usage: with_bridge.sh CLDNAV BRIDGE SCENARIO PREFIX MAP LOGDIR CMD [ARGS...]" >&2; exit 125; }
cldnav=$1 bridge=$2 scenario=$3 prefix=$4 map=$5 logs=$6
shift 6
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
"$cldnav" daemon --scenario "$scenario" --prefix "$prefix" --log-level warn --trace "$logs/trace.mcap" 2>"$logs/daemon.log" &
pids+=($!)
map_args=()
[[ "$map" == "-" ]] || map_args=(--map-file "$map")
"$bridge" --prefix "$prefix" "${map_args[@]}" 2>"$logs/bridge.log" &
pids+=($!)
status=0
"$@" || status=$?
exit $status
