#!/usr/bin/env bash
# ROS 2 names (docs/dds.md, "Naming"), verified by a Cyclone DDS peer:
#   1. liftmpc-service --ros2-names; liftmpc-client --ros2-names defines chain4 (so the
#      definition / status topics work under the ROS 2 names too);
#   2. the Cyclone peer sees the service's endpoints in discovery under rt/liftmpc/... with
#      the types liftmpc::msg::dds_::X_ (ROS 2 view /liftmpc/solution liftmpc/msg/RtiSolution),
#      none under the plain names, and solves chain4 through rt/liftmpc/estimate ->
#      rt/liftmpc/solution (SUCCESS, finite u0);
#   3. the peer with the plain liftmpc names matches nothing (exit 3), and a client without
#      --ros2-names cannot define (timeout): the option really changes the names;
#   4. the Python client with ros2_names=True solves (when the module is built).
#   ros2_names.sh SERVICE CLIENT PEER EXAMPLES DOMAIN TMPDIR
set -uo pipefail
service=$1 client=$2 peer=$3 examples=$4 domain=$5 tmp=$6
rm -rf "$tmp"; mkdir -p "$tmp"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
# Cyclone on loopback only, unicast discovery (the Fast DDS side: --transport udp).
export CYCLONEDDS_URI='<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'

"$service" --domain "$domain" --transport udp --ros2-names --stats-period 0 >"$tmp/service.log" 2>&1 &
pid=$!
trap 'kill -INT $pid 2>/dev/null; wait $pid 2>/dev/null' EXIT
cl=("$client" --domain "$domain" --transport udp --timeout-ms 20000)
out=$("${cl[@]}" --ros2-names define "$examples/chain4.json" 2>&1) || fail "define with --ros2-names: $out"
grep -q '"ACCEPTED"' <<<"$out" || fail "define not ACCEPTED: $out"
x0=$(/usr/bin/python3 -c "import json; print(','.join(repr(v) for v in json.load(open('$examples/chain4.json'))['x_init']))")

"$peer" "$domain" ros2 chain4 "$x0" 20000 >"$tmp/peer.log" 2>&1; rc=$?
cat "$tmp/peer.log"
[ $rc -eq 0 ] || fail "Cyclone peer (ROS 2 names): exit $rc"
grep -q "^solution chain4 [0-9]* status 0 u0 [-0-9.e]*,[-0-9.e]*,[-0-9.e]* " "$tmp/peer.log" || fail "no SUCCESS solution with 3 controls"
grep -q "^discovered publication rt/liftmpc/solution liftmpc::msg::dds_::RtiSolution_$" "$tmp/peer.log" ||
  fail "the service's solution writer is not rt/liftmpc/solution / liftmpc::msg::dds_::RtiSolution_"
grep -q "^discovered subscription rt/liftmpc/estimate liftmpc::msg::dds_::StateEstimate_$" "$tmp/peer.log" ||
  fail "the service's estimate reader is not rt/liftmpc/estimate / liftmpc::msg::dds_::StateEstimate_"
grep -q "^discovered subscription rt/liftmpc/ocp/definition liftmpc::msg::dds_::OcpDefinition_$" "$tmp/peer.log" ||
  fail "the service's definition reader is not under the ROS 2 names"
grep -q "^ros2 /liftmpc/solution liftmpc/msg/RtiSolution$" "$tmp/peer.log" || fail "ROS 2 view of the solution topic"
grep -q "^discovered [a-z]* liftmpc/" "$tmp/peer.log" && fail "an endpoint under the plain liftmpc names"

"$peer" "$domain" liftmpc chain4 "$x0" 3000 >"$tmp/peer_plain.log" 2>&1; rc=$?
cat "$tmp/peer_plain.log"
[ $rc -eq 3 ] || fail "Cyclone peer with the plain names: exit $rc (expected 3: nothing matched)"
out=$("$client" --domain "$domain" --transport udp --timeout-ms 2000 define "$examples/chain4.json" 2>&1); rc=$?
[ $rc -ne 0 ] || fail "a client without --ros2-names defined on a --ros2-names service: $out"
grep -q "no liftmpc-service matched\|no status within" <<<"$out" || fail "plain client: unexpected message: $out"

# The Python client with ros2_names=True (when the module is built: LIFTMPC_PYTHON set).
if [ -n "${LIFTMPC_PYTHON:-}" ]; then
  "$LIFTMPC_PYTHON" - "$domain" "$x0" <<'PY' || fail "Python client with ros2_names=True"
import sys, liftmpc
x0 = [float(v) for v in sys.argv[2].split(",")]
with liftmpc.Client(domain=int(sys.argv[1]), transport="udp", ros2_names=True, timeout=20) as c:
    s = c.solve("chain4", x0)
    print("python, ros2_names=True:", s.status, list(s.u0))
    assert s.status == "SUCCESS" and len(s.u0) == 3
PY
fi

grep -q "ROS 2 names" "$tmp/service.log" || fail "the service log does not say ROS 2 names: $(cat "$tmp/service.log")"
kill -INT $pid; wait $pid; rc=$?
trap - EXIT
[ $rc -eq 0 ] || fail "service exit code $rc"
exit $fails
