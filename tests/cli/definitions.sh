#!/usr/bin/env bash
# liftmpc-service --definitions DIR (docs/dds.md, "Startup definitions"):
#   1. a folder with chain4.json and delta_robot.json: both ACCEPTED before "ready";
#      a client solves chain4 at once (no define of its own); SIGINT -> exit 0;
#   2. a folder with an invalid OCP (N = 0), malformed JSON (a string for Ts) and a
#      duplicate id: exit 2 before starting, every error named "FILE: field: reason";
#   3. an empty folder: a warning, the service runs.
#   definitions.sh SERVICE CLIENT EXAMPLES DOMAIN TMPDIR
set -uo pipefail
service=$1 client=$2 examples=$3 domain=$4 tmp=$5
py=/usr/bin/python3
rm -rf "$tmp"
mkdir -p "$tmp/good" "$tmp/bad" "$tmp/empty"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
cp "$examples/chain4.json" "$examples/delta_robot.json" "$tmp/good/"
echo "not a definition" >"$tmp/good/README.txt"   # not *.json: ignored

wait_ready() {  # wait_ready PID LOG
  for _ in $(seq 1 300); do
    grep -q "ready" "$2" && return 0
    kill -0 "$1" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}

# 1 ---------------------------------------------------------------------------
log="$tmp/good.log"
"$service" --domain "$domain" --transport udp --stats-period 0 --definitions "$tmp/good" >"$log" 2>&1 &
pid=$!
if wait_ready $pid "$log"; then
  grep -q "definitions: .*chain4.json: ocp 'chain4' ACCEPTED" "$log" || fail "chain4 not ACCEPTED at start"
  grep -q "definitions: .*delta_robot.json: ocp 'delta_robot' ACCEPTED" "$log" || fail "delta_robot not ACCEPTED at start"
  grep -q "ready: .*2 startup definition(s)" "$log" || fail "ready line does not count the definitions"
  x0=$("$py" -c "import json,sys; print(','.join(repr(v) for v in json.load(open(sys.argv[1]))['x_init']))" "$examples/chain4.json")
  out=$("$client" --domain "$domain" --transport udp solve --ocp chain4 --x0 "$x0" 2>&1); rc=$?
  [ $rc -eq 0 ] || fail "solve of the startup OCP chain4: exit code $rc: $out"
  grep -q '"status": "SUCCESS"' <<<"$out" || fail "solve of chain4 is not SUCCESS: $out"
else
  fail "service with --definitions not ready"
fi
kill -INT $pid 2>/dev/null
wait $pid; rc=$?
[ $rc -eq 0 ] || fail "service exit code $rc on SIGINT"
cat "$log"

# 2 ---------------------------------------------------------------------------
"$py" - "$examples/chain4.json" "$tmp/bad" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
bad = sys.argv[2]
json.dump(dict(d, id="a_bad_n", N=0), open(bad + "/a_bad_n.json", "w"))
json.dump(dict(d, id="b_bad_json", Ts="fast"), open(bad + "/b_bad_json.json", "w"))
json.dump(dict(d, id="c_dup"), open(bad + "/c_dup.json", "w"))
json.dump(dict(d, id="c_dup"), open(bad + "/d_dup.json", "w"))
PY
log="$tmp/bad.log"
timeout 60 "$service" --domain "$domain" --transport udp --stats-period 0 --definitions "$tmp/bad" >"$log" 2>&1; rc=$?
cat "$log"
[ $rc -eq 2 ] || fail "invalid definitions: exit code $rc (expected 2)"
grep -q "a_bad_n.json: N: " "$log" || fail "the N = 0 file is not named with its field"
grep -q "b_bad_json.json: Ts: " "$log" || fail "the malformed file is not named with its key"
grep -q "d_dup.json: id: 'c_dup' is also defined by .*c_dup.json" "$log" || fail "the duplicate id is not reported"
grep -q "nothing started" "$log" || fail "no 'nothing started'"
grep -q "ready" "$log" && fail "the service became ready with invalid definitions"

# 3 ---------------------------------------------------------------------------
log="$tmp/empty.log"
"$service" --domain "$domain" --transport udp --stats-period 0 --definitions "$tmp/empty" >"$log" 2>&1 &
pid=$!
wait_ready $pid "$log" || fail "service with an empty --definitions folder not ready"
grep -q "warning \[liftmpc-service\] --definitions .*: no \*.json files" "$log" || fail "no warning for an empty folder"
kill -INT $pid 2>/dev/null
wait $pid || fail "service (empty folder) exit code $?"
exit $fails
