#!/usr/bin/env bash
# closed-loop --ocp FILE --scenario SCENARIO.json (docs/client.md, "Scenario files"):
#   1. the carried unicycle (examples/unicycle.json, model defined in the file) driven through
#      examples/scenarios/unicycle.json: the ref_ columns switch at t = 6 s, the outputs
#      x_pos / y_pos reach each target (within 5 cm) before the next one starts, and are far
#      from the second target when it starts (so the switch is what moved it); the PNG draws
#      the references with the outputs;
#   2. the delta robot through examples/scenarios/delta_robot.json: p within 1 mm of each
#      target at the end of its second (p_ref, angles, holding torques derived per entry);
#   3. --set alone (targets from t = 0);
#   4. errors: an unknown name, times not increasing, --scenario without --ocp (exit 2).
#   scenario.sh SERVICE CLIENT EXAMPLES DOMAIN TMPDIR
set -uo pipefail
service=$1 client=$2 examples=$3 domain=$4 tmp=$5
py=/usr/bin/python3
rm -rf "$tmp"; mkdir -p "$tmp"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
cl=("$client" --domain "$domain" --transport udp --timeout-ms 20000)

"$service" --domain "$domain" --transport udp --stats-period 0 >"$tmp/service.log" 2>&1 &
pid=$!
trap 'kill -INT $pid 2>/dev/null; wait $pid 2>/dev/null' EXIT

out=$("${cl[@]}" closed-loop --ocp "$examples/unicycle.json" --scenario "$examples/scenarios/unicycle.json" \
  --progress-every 0 --out "$tmp/u" 2>&1) || fail "unicycle scenario: $out"
echo "$out"
# The plot: the references dashed in the outputs panel, next to the outputs they set.
grep -q "title 'y_pos', .*title 'ref_x_pos', .*title 'ref_y_pos'" "$tmp/u/closed_loop.gp" ||
  fail "the plot script does not draw ref_x_pos / ref_y_pos with the outputs"
[ -s "$tmp/u/closed_loop.png" ] || fail "no closed_loop.png"
grep -q "^\[closed-loop\] target 1 (from t = 0 s) at t = 6.00 s:  x_pos = " <<<"$out" || fail "no end-of-target line for target 1"
grep -q "^\[closed-loop\] target 2 (from t = 6 s) at t = 12.00 s:  x_pos = " <<<"$out" || fail "no end-of-target line for target 2"
"$py" - "$tmp/u/closed_loop.csv" <<'PY' || fail "unicycle tracking"
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 120, len(rows)
for r in rows:
    t = float(r["t_s"]); want = (1.0, 0.5) if t < 6 - 1e-9 else (2.0, -0.3)
    assert (float(r["ref_x_pos"]), float(r["ref_y_pos"])) == want, (t, r["ref_x_pos"], r["ref_y_pos"])
    assert r["status"] == "SUCCESS", (t, r["status"])
d = lambda r, p: math.hypot(float(r["x_pos"]) - p[0], float(r["y_pos"]) - p[1])
before = [r for r in rows if float(r["t_s"]) < 6 - 1e-9][-1]
at_switch = [r for r in rows if float(r["t_s"]) >= 6 - 1e-9][0]
last = rows[-1]
print("distance to target 1 at t=%s: %.4f m; to target 2 at t=%s: %.4f m, at t=%s: %.4f m" % (
    before["t_s"], d(before, (1, 0.5)), at_switch["t_s"], d(at_switch, (2, -0.3)), last["t_s"], d(last, (2, -0.3))))
assert d(before, (1.0, 0.5)) < 0.05
assert d(at_switch, (2.0, -0.3)) > 0.5
assert d(last, (2.0, -0.3)) < 0.05
PY

out=$("${cl[@]}" closed-loop --ocp "$examples/delta_robot.json" --scenario "$examples/scenarios/delta_robot.json" \
  --no-plot --progress-every 0 --out "$tmp/d" 2>&1) || fail "delta robot scenario: $out"
echo "$out"
"$py" - "$tmp/d/closed_loop.csv" <<'PY' || fail "delta robot tracking"
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 150, len(rows)
targets = [(0.05, 0.05, -0.55), (-0.05, 0.03, -0.60), (0.0, -0.05, -0.60)]
for k, p in enumerate(targets):
    seg = [r for r in rows if k <= float(r["t_s"]) + 1e-9 < k + 1]
    assert all((float(r["ref_px"]), float(r["ref_py"]), float(r["ref_pz"])) == p for r in seg), k
    e = math.dist([float(seg[-1][n]) for n in ("px", "py", "pz")], p)
    print("target %d: |p - p*| at t=%s: %.3f mm" % (k + 1, seg[-1]["t_s"], 1e3 * e))
    assert e < 1e-3, (k, e)
PY

out=$("${cl[@]}" closed-loop --ocp "$examples/unicycle.json" --set x_pos=0.5,y_pos=0 --duration 5 --no-plot \
  --progress-every 0 --out "$tmp/s" 2>&1) || fail "--set: $out"
"$py" -c "
import csv, math, sys
r = list(csv.DictReader(open(sys.argv[1])))[-1]
e = math.hypot(float(r['x_pos']) - 0.5, float(r['y_pos']))
print('--set x_pos=0.5,y_pos=0: final distance %.4f m' % e)
sys.exit(0 if e < 0.05 else 1)" "$tmp/s/closed_loop.csv" || fail "--set: target not reached"

printf '{"targets": [{"t": 0, "set": {"x_poz": 1}}]}\n' >"$tmp/bad_name.json"
out=$("${cl[@]}" closed-loop --ocp "$examples/unicycle.json" --scenario "$tmp/bad_name.json" --no-plot --out "$tmp/b" 2>&1); rc=$?
[ $rc -eq 2 ] || fail "unknown name: exit $rc"
grep -q "scenario.targets\[0\].set: --set x_poz: no cost row of ocp 'unicycle' is named 'x_poz' (rows: x_pos" <<<"$out" ||
  fail "unknown name message: $out"
printf '{"targets": [{"t": 1, "set": {"x_pos": 1}}, {"t": 1, "set": {"x_pos": 2}}]}\n' >"$tmp/bad_t.json"
out=$("${cl[@]}" closed-loop --ocp "$examples/unicycle.json" --scenario "$tmp/bad_t.json" --no-plot --out "$tmp/b" 2>&1); rc=$?
[ $rc -eq 2 ] || fail "times not increasing: exit $rc"
grep -q "scenario.targets\[1\].t: 1.000000 is not after the previous entry's 1.000000" <<<"$out" || fail "times message: $out"
out=$("${cl[@]}" closed-loop --scenario "$examples/scenarios/unicycle.json" --no-plot --out "$tmp/b" 2>&1); rc=$?
[ $rc -eq 2 ] || fail "--scenario without --ocp: exit $rc"
grep -q "need --ocp FILE.json" <<<"$out" || fail "--scenario without --ocp: $out"

kill -INT $pid; wait $pid; rc=$?
trap - EXIT
[ $rc -eq 0 ] || fail "service exit code $rc"
exit $fails
