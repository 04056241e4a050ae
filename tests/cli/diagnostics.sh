#!/usr/bin/env bash
# liftmpc-client list / stats / top against a real service (docs/observability.md):
#   list: the header and chain4's row (model chain, 3 samples);
#   stats --ocp chain4: the service line (cpu, rss, 1 OCPs) and chain4's row;
#   stats --format json: one ServiceDiagnostics per line, chain4 with samples 3, errors 0;
#   stats --ocp nosuch: exit 1 with a warning naming it;
#   top --count 2 --no-clear: two views, exit 0;
#   list on a domain without a service: exit 1 with a warning.
#   diagnostics.sh SERVICE CLIENT EXAMPLES DOMAIN EMPTY_DOMAIN TMPDIR
set -uo pipefail
service=$1 client=$2 examples=$3 domain=$4 empty=$5 tmp=$6
rm -rf "$tmp"; mkdir -p "$tmp"
log="$tmp/service.log"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
"$service" --domain "$domain" --transport udp --stats-period 0 --diagnostics-period 0.2 >"$log" 2>&1 &
pid=$!
trap 'kill -INT $pid 2>/dev/null; wait $pid 2>/dev/null' EXIT
c=("$client" --domain "$domain" --transport udp --timeout-ms 20000)
"${c[@]}" define "$examples/chain4.json" >/dev/null || fail "define"
x0=$(/usr/bin/python3 -c "import json,sys; print(','.join(repr(v) for v in json.load(open(sys.argv[1]))['x_init']))" "$examples/chain4.json")
for _ in 1 2 3; do "${c[@]}" solve --ocp chain4 --x0 "$x0" >/dev/null || fail "solve"; done
sleep 0.6  # a diagnostics period after the last solve

out=$("${c[@]}" list 2>&1); rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "list: exit code $rc"
grep -Eq '^SERVICE +OCP +MODEL +SAMPLES +RATE_HZ' <<<"$out" || fail "list: no header"
grep -Eq "^liftmpc-service@[^ ]+:$pid +chain4 +chain +3 " <<<"$out" || fail "list: no chain4 row with 3 samples"

out=$("${c[@]}" stats --ocp chain4 2>&1); rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "stats: exit code $rc"
grep -Eq "^liftmpc-service@[^ ]+:$pid: cpu [0-9.]+%, rss [0-9.]+ MB, 1 OCPs" <<<"$out" || fail "stats: no service line"
grep -Eq '^  chain4 +[0-9.]+ +3 +[0-9.]+ +[0-9.]+ ' <<<"$out" || fail "stats: no chain4 row"

"${c[@]}" stats --format json >"$tmp/stats.json" 2>"$tmp/stats.err" || fail "stats --format json: exit code $?"
/usr/bin/python3 - "$tmp/stats.json" <<'PY' || fail "stats --format json: content"
import json, sys
lines = [l for l in open(sys.argv[1]) if l.strip()]
assert len(lines) == 1, lines
d = json.loads(lines[0])
assert d["ocp_count"] == 1, d
o = d["ocps"][0]
assert o["ocp"] == "chain4" and o["samples"] == 3 and o["errors"] == 0, o
assert o["feedback_p50_us"] > 0 and o["feedback_p99_us"] >= o["feedback_p50_us"], o
assert o["roundtrip_p50_us"] >= o["feedback_p50_us"], o
assert d["rss_mb"] > 0, d
PY

out=$("${c[@]}" stats --ocp nosuch 2>&1); rc=$?
[ $rc -eq 1 ] || fail "stats --ocp nosuch: exit code $rc (expected 1)"
grep -q "warning \[liftmpc-client\] stats: no running service has an OCP 'nosuch'" <<<"$out" || fail "stats --ocp nosuch: '$out'"

timeout 30 "${c[@]}" top --count 2 --no-clear >"$tmp/top.txt" 2>&1; rc=$?
cat "$tmp/top.txt"
[ $rc -eq 0 ] || fail "top: exit code $rc"
n=$(grep -c "^liftmpc-client top: domain $domain, 1 service(s)" "$tmp/top.txt")
[ "$n" -eq 2 ] || fail "top --count 2: $n views"
grep -q $'\033' "$tmp/top.txt" && fail "top --no-clear wrote escape sequences"

out=$("$client" --domain "$empty" --transport udp --timeout-ms 1500 list 2>&1); rc=$?
[ $rc -eq 1 ] || fail "list without a service: exit code $rc (expected 1)"
grep -q "warning \[liftmpc-client\] list: no liftmpc-service published diagnostics on domain $empty" <<<"$out" || fail "list without a service: '$out'"

kill -INT $pid
wait $pid; rc=$?
trap - EXIT
[ $rc -eq 0 ] || fail "service exit code $rc on SIGINT"
exit $fails
