#!/usr/bin/env bash
# liftmpc-service --log-level (docs/observability.md): every line is
# "<ISO 8601 UTC>Z <level> [liftmpc-service] <text>";
#   info (default): definitions ("accepted ocp") and the ready line, no debug line;
#   warning: a rejected definition's line (level warning), no accepted/ready/stats lines;
#   debug: the options line (level debug) and the info lines;
#   an unknown level exits 2 naming the accepted ones.
#   log_levels.sh SERVICE CLIENT EXAMPLES DOMAIN TMPDIR
set -uo pipefail
service=$1 client=$2 examples=$3 domain=$4 tmp=$5
rm -rf "$tmp"; mkdir -p "$tmp"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
line_re='^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}\.[0-9]{3}Z (trace|debug|info|warning|error|critical) \[liftmpc-service\] '
# A definition the service rejects (N = 0).
/usr/bin/python3 -c "
import json, sys
d = json.load(open(sys.argv[1])); d['id'] = 'bad_n'; d['N'] = 0
json.dump(d, open(sys.argv[2], 'w'))" "$examples/chain4.json" "$tmp/bad.json"
c=("$client" --domain "$domain" --transport udp --timeout-ms 20000)

run() {  # run LEVEL LOG: service at LEVEL, define chain4 (accepted) and bad.json (rejected), stop
  local level=$1 log=$2 pid rc
  "$service" --domain "$domain" --transport udp --stats-period 0.2 --log-level "$level" >"$log" 2>&1 &
  pid=$!
  "${c[@]}" define "$examples/chain4.json" >/dev/null || fail "$level: define chain4"
  "${c[@]}" define "$tmp/bad.json" >/dev/null 2>&1 && fail "$level: bad.json was accepted"
  sleep 0.6  # a statistics period with the OCP set changed
  kill -INT $pid
  wait $pid; rc=$?
  [ $rc -eq 0 ] || fail "$level: exit code $rc"
  local bad
  bad=$(grep -Ev "$line_re" "$log")
  [ -z "$bad" ] || fail "$level: lines without timestamp/level: $bad"
}

run info "$tmp/info.log"
grep -Eq " info \[liftmpc-service\] accepted ocp 'chain4'" "$tmp/info.log" || fail "info: no accepted line"
grep -Eq " info \[liftmpc-service\] ready: " "$tmp/info.log" || fail "info: no ready line"
grep -Eq " warning \[liftmpc-service\] rejected ocp 'bad_n': .*N" "$tmp/info.log" || fail "info: no rejected warning"
grep -Eq " info \[liftmpc-service\] stats: 1 OCPs" "$tmp/info.log" || fail "info: no statistics line"
grep -Eq " debug " "$tmp/info.log" && fail "info: a debug line was logged"

run warning "$tmp/warning.log"
grep -Eq " warning \[liftmpc-service\] rejected ocp 'bad_n': " "$tmp/warning.log" || fail "warning: no rejected line"
grep -Eq "accepted ocp|ready:|stats" "$tmp/warning.log" && fail "warning: info lines were logged"

run debug "$tmp/debug.log"
grep -Eq " debug \[liftmpc-service\] options: domain $domain, transport udp" "$tmp/debug.log" ||
  fail "debug: no options line"
grep -Eq " info \[liftmpc-service\] accepted ocp 'chain4'" "$tmp/debug.log" || fail "debug: no accepted line"

out=$("$service" --log-level loud 2>&1); rc=$?
[ $rc -eq 2 ] || fail "--log-level loud: exit code $rc (expected 2)"
grep -q "unknown level 'loud' (expected trace, debug, info, warning, error, critical, off)" <<<"$out" ||
  fail "--log-level loud: message '$out'"
for f in info warning debug; do echo "---- $f"; cat "$tmp/$f.log"; done
exit $fails
