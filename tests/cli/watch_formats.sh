#!/usr/bin/env bash
# liftmpc-client watch --format csv|table (docs/client.md): against a real service, with
# solves from another client, the header then exactly --count rows: csv with 9 fields
# (u0 as ';'-separated values), table as one short line per solution.
#   watch_formats.sh SERVICE CLIENT EXAMPLES DOMAIN TMPDIR
set -uo pipefail
service=$1 client=$2 examples=$3 domain=$4 tmp=$5
rm -rf "$tmp"; mkdir -p "$tmp"
log="$tmp/service.log"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
"$service" --domain "$domain" --transport udp --stats-period 0 >"$log" 2>&1 &
pid=$!
trap 'kill -INT $pid 2>/dev/null; wait $pid 2>/dev/null' EXIT
for _ in $(seq 1 300); do grep -q ready "$log" && break; sleep 0.1; done
c=("$client" --domain "$domain" --transport udp)
"${c[@]}" define "$examples/chain4.json" >/dev/null || fail "define"
x0=$(/usr/bin/python3 -c "import json,sys; print(','.join(repr(v) for v in json.load(open(sys.argv[1]))['x_init']))" "$examples/chain4.json")
for fmt in csv table; do
  out="$tmp/watch.$fmt"
  "${c[@]}" watch --ocp chain4 --count 2 --seconds 60 --format "$fmt" >"$out" 2>"$out.err" &
  wpid=$!
  # solve until the watcher has its two (it needs a moment to match)
  for _ in $(seq 1 100); do
    kill -0 $wpid 2>/dev/null || break
    "${c[@]}" solve --ocp chain4 --x0 "$x0" >/dev/null 2>&1
    sleep 0.2
  done
  wait $wpid || fail "watch --format $fmt: exit code $?: $(cat "$out.err")"
  cat "$out"
  [ "$(wc -l <"$out")" -eq 3 ] || fail "$fmt: expected a header and 2 rows"
  if [ "$fmt" = csv ]; then
    [ "$(head -1 "$out")" = "ocp_id,sequence,stamp_ns,status,feedback_us,preparation_us,qp_iterations,cost,u0" ] ||
      fail "csv header: $(head -1 "$out")"
    tail -n 2 "$out" | awk -F, 'NF != 9 || $1 != "chain4" || $4 != "SUCCESS" || split($9, u, ";") != 3 {bad=1} END {exit bad}' ||
      fail "csv rows are not 9 fields of a SUCCESS solution with 3 controls"
  else
    head -1 "$out" | grep -q "^ocp_id .*feedback_us" || fail "table header"
    tail -n 2 "$out" | awk 'length($0) > 200 || $1 != "chain4" || $3 != "SUCCESS" {bad=1} END {exit bad}' ||
      fail "table rows are not short SUCCESS lines"
  fi
done
kill -INT $pid; wait $pid || fail "service exit code $?"
trap - EXIT
exit $fails
