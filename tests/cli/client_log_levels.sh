#!/usr/bin/env bash
# liftmpc-client --log-level (docs/observability.md): the same levels and line format as the
# service's, "<ISO 8601 UTC>Z <level> [liftmpc-client] <text>" on stderr; results on stdout.
#   info (default): watch's progress lines (info) and its warnings; no debug line;
#   warning: the warnings only; error: an error line, no warning; off: nothing (exit codes kept);
#   debug: the options line; an unknown level exits 2 naming the accepted ones.
# No service is needed (domain DOMAIN has none).
#   client_log_levels.sh CLIENT EXAMPLES DOMAIN TMPDIR
set -uo pipefail
client=$1 examples=$2 domain=$3 tmp=$4
rm -rf "$tmp"; mkdir -p "$tmp"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
line_re='^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}\.[0-9]{3}Z (trace|debug|info|warning|error|critical) \[liftmpc-client\] '
watch() {  # watch LEVEL: a watch that finds no service (exit 1), stderr into $tmp/LEVEL.log
  "$client" --domain "$domain" --transport udp --timeout-ms 300 --log-level "$1" watch --ocp x --seconds 0.3 \
    >"$tmp/$1.out" 2>"$tmp/$1.log"
  local rc=$?
  [ $rc -eq 1 ] || fail "$1: watch exit code $rc (expected 1)"
  local bad
  bad=$(grep -Ev "$line_re" "$tmp/$1.log")
  [ -z "$bad" ] || fail "$1: lines without timestamp/level: $bad"
}
watch info
grep -Eq " info \[liftmpc-client\] \[watch\] domain $domain, OCP x: waiting" "$tmp/info.log" || fail "info: no progress line"
grep -Eq " warning \[liftmpc-client\] \[watch\] no liftmpc-service matched on domain $domain" "$tmp/info.log" ||
  fail "info: no warning"
grep -q " debug " "$tmp/info.log" && fail "info: a debug line"
watch warning
grep -q " warning \[liftmpc-client\] \[watch\] no liftmpc-service matched" "$tmp/warning.log" || fail "warning: no warning"
grep -q " info " "$tmp/warning.log" && fail "warning: an info line"
watch off
[ -s "$tmp/off.log" ] && fail "off: stderr not empty: $(cat "$tmp/off.log")"
watch debug
grep -Eq " debug \[liftmpc-client\] options: domain $domain, transport udp, profile '', timeout 300 ms, liftmpc names" \
  "$tmp/debug.log" || fail "debug: no options line"

# An input error: level error, exit 2; hidden by off (exit code kept), nothing on stdout.
out=$("$client" --log-level error target "$examples/delta_robot.json" --set qx=1 2>&1 >/dev/null); rc=$?
[ $rc -eq 2 ] || fail "error: exit code $rc"
grep -Eq "$line_re" <<<"$out" && grep -q " error \[liftmpc-client\] target: --set qx: no cost row" <<<"$out" ||
  fail "error: no error line: '$out'"
out=$("$client" --log-level off target "$examples/delta_robot.json" --set qx=1 2>&1); rc=$?
[ $rc -eq 2 ] || fail "off: exit code $rc"
[ -z "$out" ] || fail "off: printed '$out'"
# Results stay on stdout whatever the level.
"$client" --log-level off target "$examples/delta_robot.json" --names >"$tmp/names.out" 2>&1 || fail "--names"
grep -q "^rows: px py pz" "$tmp/names.out" || fail "--log-level off hid the result"

out=$("$client" --log-level loud list 2>&1); rc=$?
[ $rc -eq 2 ] || fail "--log-level loud: exit code $rc (expected 2)"
grep -q "unknown level 'loud' (expected trace, debug, info, warning, error, critical, off)" <<<"$out" ||
  fail "--log-level loud: message '$out'"
for f in info warning debug; do echo "---- $f"; cat "$tmp/$f.log"; done
exit $fails
