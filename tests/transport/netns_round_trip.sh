#!/usr/bin/env bash
# An action round trip over UDP between two network namespaces joined by a veth pair: the robot
# (canopy_dds_peer server) in one, the planner (canopy_dds_peer planner) in the other, so that
# the only way between them is the veth link (canopy's participants use UDPv4 only, no shared
# memory). Discovery is Fast DDS's multicast on that link. The namespaces and links are this
# script's own and are removed on every exit.
#
#   netns_round_trip.sh PEER DOMAIN
#
# Exits 0 on success, 77 (ctest SKIP_RETURN_CODE) where network namespaces cannot be created
# (not root, no CAP_SYS_ADMIN, a container without them), 1 on failure.
set -uo pipefail
peer=${1:?usage: netns_round_trip.sh PEER DOMAIN}
domain=${2:?usage: netns_round_trip.sh PEER DOMAIN}
channel=/robot1/navigate
tag=$$
ns_robot=canopy_robot_$tag
ns_planner=canopy_planner_$tag
veth_robot=cvr$tag
veth_planner=cvp$tag
# 10.x inside these two namespaces only: no other host is ever addressed.
addr_robot=10.213.$((tag % 250)).1
addr_planner=10.213.$((tag % 250)).2
workdir=$(mktemp -d)
robot_pid=

cleanup() {
  if [[ -n $robot_pid ]]; then kill -9 "$robot_pid" 2>/dev/null; wait "$robot_pid" 2>/dev/null; fi
  ip netns del "$ns_robot" 2>/dev/null
  ip netns del "$ns_planner" 2>/dev/null
  ip link del "$veth_robot" 2>/dev/null
  rm -rf "$workdir"
}
trap cleanup EXIT

if ! command -v ip >/dev/null; then
  echo "SKIP: no 'ip' command (iproute2), so no network namespaces"
  exit 77
fi
if ! err=$(ip netns add "$ns_robot" 2>&1); then
  echo "SKIP: network namespaces are not permitted here (ip netns add: $err)"
  exit 77
fi
if ! err=$(ip netns add "$ns_planner" 2>&1) ||
  ! err=$(ip link add "$veth_robot" type veth peer name "$veth_planner" 2>&1); then
  echo "SKIP: cannot create a network namespace or a veth pair here: $err"
  exit 77
fi

set -e
ip link set "$veth_robot" netns "$ns_robot"
ip link set "$veth_planner" netns "$ns_planner"
for side in robot planner; do
  ns_var=ns_$side veth_var=veth_$side addr_var=addr_$side
  ns=${!ns_var} veth=${!veth_var} addr=${!addr_var}
  ip -n "$ns" link set lo up
  ip -n "$ns" addr add "$addr/24" dev "$veth"
  ip -n "$ns" link set "$veth" up multicast on
  ip -n "$ns" route add 224.0.0.0/4 dev "$veth"  # DDS discovery multicast goes out the veth
done
set +e

echo "robot in $ns_robot ($addr_robot), planner in $ns_planner ($addr_planner), domain $domain"
ip netns exec "$ns_robot" "$peer" server "$domain" "$channel" RRS >"$workdir/robot.out" 2>&1 &
robot_pid=$!
for _ in $(seq 100); do
  grep -qx ready "$workdir/robot.out" && break
  sleep 0.1
done
if ! grep -qx ready "$workdir/robot.out"; then
  echo "FAIL: the robot never got ready"; cat "$workdir/robot.out"; exit 1
fi

ip netns exec "$ns_planner" timeout 30 "$peer" planner "$domain" "$channel" 3 4 >"$workdir/planner.out" 2>&1
rc=$?
cat "$workdir/planner.out"
if [[ $rc -ne 0 ]] || ! grep -qx "done success 3 4" "$workdir/planner.out"; then
  echo "FAIL: no action round trip between the namespaces (planner exit $rc)"
  echo "--- robot:"; cat "$workdir/robot.out"
  exit 1
fi
if ! grep -qx "start 1" "$workdir/robot.out"; then
  echo "FAIL: the robot never started the action"; cat "$workdir/robot.out"; exit 1
fi
echo "PASS: action round trip over UDP across two network namespaces"
