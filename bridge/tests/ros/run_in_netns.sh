#!/usr/bin/env bash
# Run CMD ARGS... inside a fresh, private network namespace whose only
# interface is loopback (up, multicast on), so that DDS discovery and traffic
# can never leave the test.
#
# Usage: run_in_netns.sh CMD [ARGS...]
#
# Needs root (or CAP_SYS_ADMIN), `unshare` (Debian: util-linux) and `ip`
# (Debian: iproute2). Fails (status 125) with a message naming what is
# missing; never runs CMD outside a fresh namespace. Otherwise the status is
# CMD's. The namespace ends with its last process.
#
# ROS_DOMAIN_ID is left to the caller: each namespace is a network of its own,
# so tests in separate namespaces cannot hear each other whatever the domain;
# processes sharing one namespace share domain 0 unless the caller sets it.
set -euo pipefail

die() {
    echo "run_in_netns.sh: $*" >&2
    exit 125
}

[[ $# -ge 1 ]] || die "usage: run_in_netns.sh CMD [ARGS...]"

# The re-executed inner run is told apart by CLDNAV_NETNS_OUTER, holding the
# outer namespace's id. Whatever its value, the inner run goes on only in a
# namespace other than that one which is fresh (no interface up yet; besides
# lo, the kernel may add fallback tunnel devices, all down), so an inherited or
# stray value cannot make CMD run unisolated.
current_netns() {
    readlink /proc/self/ns/net
}

if [[ -z "${CLDNAV_NETNS_OUTER:-}" ]]; then
    command -v unshare >/dev/null || die "'unshare' not found (Debian package util-linux)"
    command -v ip >/dev/null || die "'ip' not found (Debian package iproute2)"
    unshare -n true 2>/dev/null ||
        die "cannot create a network namespace with 'unshare -n' (needs root or CAP_SYS_ADMIN)"
    CLDNAV_NETNS_OUTER="$(current_netns)" exec unshare -n -- "$BASH" "$0" "$@"
fi

outer=$CLDNAV_NETNS_OUTER
unset CLDNAV_NETNS_OUTER
[[ "$(current_netns)" != "$outer" ]] ||
    die "CLDNAV_NETNS_OUTER is set but this is still the outer network namespace"
up_links=$(ip -o link show up | awk -F': ' '{printf " %s", $2}')
[[ -z "$up_links" ]] ||
    die "not a fresh network namespace (CLDNAV_NETNS_OUTER inherited?), interfaces up:$up_links"

ip link set lo up || die "'ip link set lo up' failed"
ip link set lo multicast on || die "'ip link set lo multicast on' failed"

exec "$@"
