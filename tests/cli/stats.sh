#!/usr/bin/env bash
# Statistics only when something changed, or on request (docs/cli.md):
#   an idle service with --stats-period 0.3 prints no statistics line in 1.5 s; after
#   two solves exactly one report follows (samples 2), then none while idle; SIGUSR1
#   prints one at once.
#   stats.sh SERVICE CLIENT EXAMPLES DOMAIN TMPDIR
set -uo pipefail
service=$1 client=$2 examples=$3 domain=$4 tmp=$5
rm -rf "$tmp"; mkdir -p "$tmp"
log="$tmp/service.log"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
"$service" --domain "$domain" --transport udp --stats-period 0.3 >"$log" 2>&1 &
pid=$!
trap 'kill -INT $pid 2>/dev/null; wait $pid 2>/dev/null' EXIT
for _ in $(seq 1 300); do grep -q ready "$log" && break; sleep 0.1; done
grep -q ready "$log" || { cat "$log"; echo "FAIL: not ready" >&2; exit 1; }
sleep 1.5
n=$(grep -c "\] stats:" "$log")
[ "$n" -eq 0 ] || fail "an idle service printed $n statistics lines"
c=("$client" --domain "$domain" --transport udp)
"${c[@]}" define "$examples/chain4.json" >/dev/null || fail "define"
x0=$(/usr/bin/python3 -c "import json,sys; print(','.join(repr(v) for v in json.load(open(sys.argv[1]))['x_init']))" "$examples/chain4.json")
"${c[@]}" solve --ocp chain4 --x0 "$x0" >/dev/null || fail "solve 1"
"${c[@]}" solve --ocp chain4 --x0 "$x0" >/dev/null || fail "solve 2"
sleep 1.5
n=$(grep -c "\] stats:" "$log")
[ "$n" -ge 1 ] || fail "no statistics after the solves"
grep -q "stats ocp 'chain4' (chain): samples 2 " "$log" || fail "the report does not count 2 samples"
before=$n
sleep 1.5
n=$(grep -c "\] stats:" "$log")
[ "$n" -eq "$before" ] || fail "unchanged statistics were printed again ($before -> $n lines)"
kill -USR1 $pid
sleep 0.5
grep -q "\] stats: .*(SIGUSR1)" "$log" || fail "SIGUSR1 printed no statistics"
kill -INT $pid
wait $pid; rc=$?
trap - EXIT
[ $rc -eq 0 ] || fail "exit code $rc on SIGINT"
cat "$log"
exit $fails
