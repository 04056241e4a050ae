#!/usr/bin/env bash
# Targets by cost-row name (docs/client.md, "Targets by name"):
#   1. target --names lists the delta robot's rows by name: the states selected by Vx
#      (px ... I3; the angles theta have no cost row) and the controls selected by Vu
#      (dT1..dT3);
#   2. target --set px=..,py=..,pz=.. writes p_ref and every dependent reference; they are
#      checked against an independent computation here (closed-form inverse kinematics and
#      the static holding torques, in Python), and a real service driven at x0 = that
#      reference state (with its angles) converges to u0 = 0 (the references are an
#      equilibrium), while a hand edit of only px/py/pz and p_ref does not;
#   3. --params FIT.json (m 0.05 -> 0.06, both FIT.json forms): the holding torques of the
#      references and of x_init scale by 1.2 (they are linear in m), the target stays; a
#      fit of another model is refused;
#   4. errors (unknown name, bad value, out-of-reach target: exit 2, nothing written);
#      chain4 and the carried unicycle by their names; solve --set.
#   3b. a real liftmpc-fit output (simulate + identify of examples/fit/true_params.json):
#      its parameters, p_ref kept, every reference and x_init consistent with them;
#   references.sh SERVICE CLIENT EXAMPLES DOMAIN TMPDIR [LIFTMPC_FIT]
set -uo pipefail
service=$1 client=$2 examples=$3 domain=$4 tmp=$5 fit=${6:-}
py=/usr/bin/python3
rm -rf "$tmp"; mkdir -p "$tmp"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
cl=("$client" --domain "$domain" --transport udp --timeout-ms 20000)
robot="$examples/delta_robot.json"

out=$("$client" target "$robot" --names 2>&1) || fail "target --names: $out"
echo "$out"
grep -qx "rows: px py pz dtheta1 dtheta2 dtheta3 vx vy vz T1 T2 T3 I1 I2 I3 dT1 dT2 dT3" <<<"$out" ||
  fail "stage row names: $out"
grep -qx "terminal rows: px py pz dtheta1 dtheta2 dtheta3 vx vy vz" <<<"$out" || fail "terminal row names: $out"

"$client" target "$robot" --set px=0.05,py=-0.03,pz=-0.6 --out "$tmp/t.json" || fail "target --set"
# Independent check of the derived references, the hand edit a user would make without
# the helper (px/py/pz rows and p_ref only), and x0 = the consistent reference state.
# The delta robot's reference state for parameters P (l, l_arm, m, J, g, p_ref), computed
# here independently of liftmpc: closed-form inverse kinematics, then the static forces.
cat >"$tmp/delta_ref.py" <<'PY'
import math
def reference_state(P):
    l, la, m, g = P[0], P[1], P[2], P[4]
    p = list(P[5:8])
    ca, sa = [1.0, -0.5, -0.5], [0.0, math.sqrt(3) / 2, -math.sqrt(3) / 2]
    # Inverse kinematics per arm: A cos(th) + B sin(th) = C, the branch nearest to 0.
    th = []
    for k in range(3):
        A = ca[k] * p[0] + sa[k] * p[1]; B = p[2]
        C = (sum(v * v for v in p) + la * la - l * l) / (2 * la)
        phi = math.atan2(B, A); a = math.acos(C / math.hypot(A, B))
        c = [math.remainder(phi + a, 2 * math.pi), math.remainder(phi - a, 2 * math.pi)]
        th.append(min(c, key=abs))
    # Static forces: sum_k 2 d_k z_k = (0, 0, -m g); T_k = dc_k/dth_k z_k.
    d = [[p[i] - e for i, e in enumerate((la * ca[k] * math.cos(th[k]), la * sa[k] * math.cos(th[k]), la * math.sin(th[k])))] for k in range(3)]
    for k in range(3):
        assert abs(sum(v * v for v in d[k]) - l * l) < 1e-12, ("IK", k)
    M = [[2 * d[k][i] for k in range(3)] for i in range(3)]
    det = lambda M: (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
                     + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]))
    rhs = [0.0, 0.0, -m * g]
    z = []
    for k in range(3):
        Mk = [row[:] for row in M]
        for i in range(3): Mk[i][k] = rhs[i]
        z.append(det(Mk) / det(M))
    T = []
    for k in range(3):
        rap = (-la * ca[k] * math.sin(th[k]), -la * sa[k] * math.sin(th[k]), la * math.cos(th[k]))
        T.append(-2 * sum(d[k][i] * rap[i] for i in range(3)) * z[k])
    return th + p + [0.0] * 6 + T + [0.0] * 3
PY
"$py" - "$robot" "$tmp/t.json" "$tmp/hand.json" <<'PY' || fail "t.json content"
import json, sys
sys.path.insert(0, sys.argv[2].rsplit("/", 1)[0])
from delta_ref import reference_state
d0 = json.load(open(sys.argv[1])); t = json.load(open(sys.argv[2]))
P = t["model_parameters"]
assert P[5:8] == [0.05, -0.03, -0.6], P
assert P[:5] == d0["model_parameters"][:5]
p = P[5:8]
x = reference_state(P)
T = x[12:15]
rows = "px py pz dtheta1 dtheta2 dtheta3 vx vy vz T1 T2 T3 I1 I2 I3".split()
names = ["theta1","theta2","theta3","px","py","pz","dtheta1","dtheta2","dtheta3","vx","vy","vz","T1","T2","T3","I1","I2","I3"]
y, yN = t["cost"]["yref"], t["cost"]["yref_N"]
assert len(y) == 18 and len(yN) == 9, (len(y), len(yN))
for r, n in enumerate(rows):
    assert abs(y[r] - x[names.index(n)]) < 1e-10, (n, y[r], x[names.index(n)])
for r in range(9):
    assert abs(yN[r] - x[names.index(rows[r])]) < 1e-10, ("yref_N", rows[r])
assert y[15:18] == [0.0, 0.0, 0.0], y[15:18]
assert abs(T[0] - d0["cost"]["yref"][9]) > 1e-3, ("the target's holding torque equals the central one", T)
print("holding torques at the target:", T, "(central:", d0["cost"]["yref"][9:12], ")")
h = json.loads(json.dumps(d0)); h["id"] = "hand"
for r, v in enumerate(p):
    h["cost"]["yref"][r] = v; h["cost"]["yref_N"][r] = v
h["model_parameters"][5:8] = p
json.dump(h, open(sys.argv[3], "w"))
open(sys.argv[2] + ".x0", "w").write(",".join(repr(v) for v in x))
PY

"$service" --domain "$domain" --transport udp --stats-period 0 >"$tmp/service.log" 2>&1 &
pid=$!
trap 'kill -INT $pid 2>/dev/null; wait $pid 2>/dev/null' EXIT
"${cl[@]}" define "$tmp/t.json" >/dev/null || fail "define t.json"
"${cl[@]}" define "$tmp/hand.json" >/dev/null || fail "define hand.json"
x0=$(cat "$tmp/t.json.x0")
norm() { "$py" -c "import json,sys; s=json.load(sys.stdin); print(max(abs(v) for v in s['u0']) if s['u0'] else 'nan')"; }
u=nan h=nan
for i in $(seq 1 10); do
  u=$("${cl[@]}" solve --ocp delta_robot --x0 "$x0" | norm)
  h=$("${cl[@]}" solve --ocp hand --x0 "$x0" | norm)
done
echo "after 10 RTI steps at the target state: max|u0| derived $u, hand-edited $h"
"$py" -c "import sys; sys.exit(0 if float(sys.argv[1]) < 1e-6 else 1)" "$u" || fail "derived references: u0 = $u, not ~0"
"$py" -c "import sys; sys.exit(0 if float(sys.argv[1]) > 1e-3 else 1)" "$h" || fail "hand edit: u0 = $h (expected clearly nonzero)"

# 3. fitted parameters, both FIT.json forms
printf '{"model": "delta_robot", "model_parameters": [0.6, 0.2, 0.06, 0.1, 9.81, 0, 0, -0.5657]}\n' >"$tmp/fit.json"
printf '{"model": "delta_robot", "parameters": {"m": 0.06}}\n' >"$tmp/fit2.json"
"$client" target "$tmp/t.json" --params "$tmp/fit.json" --out "$tmp/fit_t.json" || fail "target --params"
"$client" target "$tmp/t.json" --params "$tmp/fit2.json" --out "$tmp/fit2_t.json" || fail "target --params (parameters)"
for f in fit_t fit2_t; do
"$py" - "$tmp/t.json" "$tmp/$f.json" <<'PY' || fail "--params content ($f)"
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
assert b["model_parameters"][2] == 0.06 and b["model_parameters"][5:8] == a["model_parameters"][5:8], b["model_parameters"]
for r in (9, 10, 11):  # the T1..T3 rows
    ra = b["cost"]["yref"][r] / a["cost"]["yref"][r]
    assert abs(ra - 1.2) < 1e-9, (r, ra)
    rx = b["x_init"][r + 3] / a["x_init"][r + 3]  # x_init T1..T3 = x[12..14]
    assert abs(rx - 1.2) < 1e-9, (r, "x_init", rx)
assert b["cost"]["yref"][:3] == a["cost"]["yref"][:3]
PY
done
if [ -n "$fit" ]; then
  "$fit" simulate --params "$examples/fit/true_params.json" --out "$tmp/data.csv" --noise 1e-4 >"$tmp/simulate.log" 2>&1 ||
    fail "liftmpc-fit simulate: $(tail -3 "$tmp/simulate.log")"
  "$fit" identify --data "$tmp/data.csv" --out "$tmp/fit_real.json" >"$tmp/identify.log" 2>&1 ||
    fail "liftmpc-fit identify: $(tail -3 "$tmp/identify.log")"
  "$client" target "$tmp/t.json" --params "$tmp/fit_real.json" --out "$tmp/fit_real_t.json" ||
    fail "target --params (liftmpc-fit output)"
  "$py" - "$tmp/t.json" "$tmp/fit_real.json" "$tmp/fit_real_t.json" <<'PY' || fail "liftmpc-fit output -> definition"
import json, sys
sys.path.insert(0, sys.argv[1].rsplit("/", 1)[0])
from delta_ref import reference_state
t, f, b = (json.load(open(a)) for a in sys.argv[1:4])
P = b["model_parameters"]
assert P[:5] == f["model_parameters"][:5], (P, f["model_parameters"])
assert abs(P[0] - 0.62) < 1e-3 and abs(P[2] - 0.06) < 1e-3, P  # the fit found the truth
assert P[5:8] == t["model_parameters"][5:8], P
x = reference_state(P)
names = ["theta1","theta2","theta3","px","py","pz","dtheta1","dtheta2","dtheta3","vx","vy","vz","T1","T2","T3","I1","I2","I3"]
rows = "px py pz dtheta1 dtheta2 dtheta3 vx vy vz T1 T2 T3 I1 I2 I3".split()
for r, n in enumerate(rows):
    assert abs(b["cost"]["yref"][r] - x[names.index(n)]) < 1e-10, (n, b["cost"]["yref"][r], x[names.index(n)])
xi = reference_state(P[:5] + b["x_init"][3:6])  # at rest at x_init's own position
assert all(abs(u - v) < 1e-10 for u, v in zip(b["x_init"], xi)), (b["x_init"], xi)
print("liftmpc-fit output: l %.5f l_arm %.5f m %.5f J %.5f -> T* %s" % (P[0], P[1], P[2], P[3], x[12:15]))
PY
fi
printf '{"model": "chain", "model_parameters": [4, 0.03, 1, 0.033, 9.81]}\n' >"$tmp/fit_chain.json"
out=$("$client" target "$tmp/t.json" --params "$tmp/fit_chain.json" 2>&1); rc=$?
[ $rc -eq 2 ] || fail "fit of another model: exit code $rc"
grep -q "the fit is of model 'chain', the definition's is 'delta_robot'" <<<"$out" || fail "other model message: $out"

# 4. errors and other models
out=$("$client" target "$robot" --set qx=1 --out "$tmp/never.json" 2>&1); rc=$?
[ $rc -eq 2 ] || fail "unknown name: exit code $rc"
[ ! -e "$tmp/never.json" ] || fail "unknown name: a file was written"
grep -q "no cost row of ocp 'delta_robot' is named 'qx' (rows: px py pz dtheta1" <<<"$out" || fail "unknown name message: $out"
out=$("$client" target "$robot" --set px=abc 2>&1); rc=$?
[ $rc -eq 2 ] || fail "bad value: exit code $rc"
grep -q "set px: 'abc' is not a finite number" <<<"$out" || fail "bad value message: $out"
out=$("$client" target "$robot" --set pz=-2 2>&1); rc=$?
[ $rc -eq 2 ] || fail "out of reach: exit code $rc"
grep -q "target (px, py, pz) = (0, 0, -2): " <<<"$out" || fail "out of reach message: $out"
names=$("$client" target "$examples/chain4.json" --names) || fail "chain4 --names"
first=$(sed -n 's/^rows: \([^ ]*\).*/\1/p' <<<"$names")
[ -n "$first" ] && [ "${first:0:1}" != y ] || fail "chain4 rows are not named by state: $names"
"$client" target "$examples/chain4.json" --set "$first=0.25" --out "$tmp/c.json" || fail "chain4 --set $first"
"$py" -c "
import json, sys
d = json.load(open(sys.argv[1])); y = d['cost']['yref']; yN = d['cost']['yref_N']
assert y[0] == 0.25 and yN[0] == 0.25, (y[:3], yN[:3])" "$tmp/c.json" || fail "chain4 yref[0] / yref_N[0] not set"
names=$("$client" target "$examples/unicycle.json" --names) || fail "unicycle --names"
echo "$names"
"$client" target "$examples/unicycle.json" --set "$(sed -n 's/^rows: \([^ ]*\).*/\1/p' <<<"$names")=1.5" >/dev/null ||
  fail "unicycle (carried model) --set"
# solve --set: the new references travel with the estimate
out=$("${cl[@]}" solve --ocp delta_robot --x0 "$x0" --definition "$tmp/t.json" --set px=0.04 2>&1) || fail "solve --set: $out"
grep -q '"status": "SUCCESS"' <<<"$out" || fail "solve --set not SUCCESS: $out"
kill -INT $pid; wait $pid; rc=$?
trap - EXIT
[ $rc -eq 0 ] || fail "service exit code $rc"
exit $fails
