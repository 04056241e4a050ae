#!/usr/bin/env bash
# Warnings where a user expects one (docs/cli.md): `liftmpc-client watch` that received
# nothing says why and exits 1:
#   - a running service (domain D1), an OCP nobody defined: "no solution for OCP 'nosuch'";
#   - no service at all (domain D2): "no liftmpc-service matched".
#   watch_warning.sh SERVICE CLIENT D1 D2 TMPDIR
set -uo pipefail
service=$1 client=$2 d1=$3 d2=$4 tmp=$5
mkdir -p "$tmp"
log="$tmp/service.log"
"$service" --domain "$d1" --transport udp --stats-period 0 >"$log" 2>&1 &
pid=$!
trap 'kill -INT $pid 2>/dev/null; wait $pid 2>/dev/null' EXIT
for _ in $(seq 1 200); do
  grep -q ready "$log" && break
  kill -0 $pid 2>/dev/null || { cat "$log"; echo "FAIL: service exited" >&2; exit 1; }
  sleep 0.1
done
grep -q ready "$log" || { cat "$log"; echo "FAIL: service not ready" >&2; exit 1; }
fails=0
out=$("$client" --domain "$d1" --transport udp watch --ocp nosuch --seconds 2 2>&1); rc=$?
echo "$out"
[ $rc -eq 1 ] || { echo "FAIL: watch of an unknown OCP: exit code $rc (expected 1)" >&2; fails=1; }
grep -q "warning \[liftmpc-client\] \[watch\] no solution for OCP 'nosuch'" <<<"$out" || { echo "FAIL: no warning for OCP nosuch" >&2; fails=1; }
grep -q "0 solutions" <<<"$out" || { echo "FAIL: no count" >&2; fails=1; }
out=$("$client" --domain "$d2" --transport udp --timeout-ms 500 watch --ocp nosuch --seconds 1 2>&1); rc=$?
echo "$out"
[ $rc -eq 1 ] || { echo "FAIL: watch without a service: exit code $rc (expected 1)" >&2; fails=1; }
grep -q "warning \[liftmpc-client\] \[watch\] no liftmpc-service matched on domain $d2" <<<"$out" || { echo "FAIL: no warning about the missing service" >&2; fails=1; }
kill -INT $pid
wait $pid; rc=$?
trap - EXIT
[ $rc -eq 0 ] || { cat "$log"; echo "FAIL: service exit code $rc on SIGINT" >&2; fails=1; }
exit $fails
