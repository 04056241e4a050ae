#!/usr/bin/env bash
# python/examples/solve.py against a real service: exit 0, 5 steps, the callback saw them.
#   run_example.sh SERVICE PYTHON EXAMPLE OCP.json DOMAIN TMPDIR
set -uo pipefail
service=$1 python=$2 example=$3 ocp=$4 domain=$5 tmp=$6
mkdir -p "$tmp"
log="$tmp/service-example.log"
"$service" --domain "$domain" --transport udp --stats-period 0 >"$log" 2>&1 &
pid=$!
trap 'kill -INT $pid 2>/dev/null; wait $pid 2>/dev/null' EXIT
for _ in $(seq 1 200); do grep -q ready "$log" && break; sleep 0.1; done
out=$("$python" "$example" --domain "$domain" --transport udp "$ocp" 2>&1); rc=$?
echo "$out"
[ $rc -eq 0 ] || { echo "FAIL: exit code $rc" >&2; exit 1; }
[ "$(grep -c 'u0 = ' <<<"$out")" -eq 5 ] || { echo "FAIL: expected 5 steps" >&2; exit 1; }
grep -q "callback saw [1-9]" <<<"$out" || { echo "FAIL: the callback saw nothing" >&2; exit 1; }
"$python" "$example" --version | grep -q "liftmpc (Python) " || { echo "FAIL: --version" >&2; exit 1; }
