#!/usr/bin/env bash
# The Debian packages (docs/packaging.md), built from BUILD_DIR by cpack and inspected:
#   deb_check.sh BUILD_DIR OUT_DIR VERSION [CPACK] [with-python|no-python]
# 1. `cpack -G DEB` writes liftmpc_VERSION-1_ARCH.deb and liftmpc-dev_VERSION-1_ARCH.deb;
# 2. `dpkg-deb -I`: names, version, declared dependencies (Fast DDS from dpkg-shlibdeps,
#    the -dev packages of the SDK), the maintainer scripts;
# 3. `dpkg-deb -c`: the binaries, the systemd unit, share/liftmpc, docs in liftmpc;
#    headers, libraries and the CMake package in liftmpc-dev (and not the other way round);
# 4. the unpacked binaries print "NAME VERSION" for --version; the unit passes
#    `systemd-analyze verify` (no warning) with the unpacked binary;
# 5. `apt-get install --simulate ./liftmpc_*.deb ./liftmpc-dev_*.deb` resolves every
#    dependency from the configured Debian archive (nothing is installed).
set -euo pipefail
build=$1 out=$2 version=$3 cpack=${4:-cpack} python=${5:-with-python}
fail() { echo "FAIL: $*" >&2; exit 1; }
rm -rf "$out"
mkdir -p "$out"
if ! "$cpack" -G DEB --config "$build/CPackConfig.cmake" -B "$out" >"$out/cpack.log" 2>&1; then
  cat "$out/cpack.log" >&2
  fail "cpack -G DEB failed"
fi
shopt -s nullglob
mains=("$out"/liftmpc_"$version"-1_*.deb)
devs=("$out"/liftmpc-dev_"$version"-1_*.deb)
[ ${#mains[@]} -eq 1 ] || fail "expected one liftmpc_${version}-1_*.deb in $out, got: $(ls "$out")"
[ ${#devs[@]} -eq 1 ] || fail "expected one liftmpc-dev_${version}-1_*.deb in $out, got: $(ls "$out")"
main=${mains[0]} dev=${devs[0]}
echo "built: $(basename "$main") ($(du -k "$main" | cut -f1) KiB), $(basename "$dev") ($(du -k "$dev" | cut -f1) KiB)"

field() { dpkg-deb -f "$1" "$2"; }
[ "$(field "$main" Package)" = liftmpc ] || fail "Package: $(field "$main" Package)"
[ "$(field "$dev" Package)" = liftmpc-dev ] || fail "Package: $(field "$dev" Package)"
for d in "$main" "$dev"; do
  [ "$(field "$d" Version)" = "${version}-1" ] || fail "$(basename "$d"): Version $(field "$d" Version)"
  [ "$(field "$d" Architecture)" = "$(dpkg --print-architecture)" ] || fail "$(basename "$d"): Architecture"
  [ -n "$(field "$d" Maintainer)" ] || fail "$(basename "$d"): no Maintainer"
  [ -n "$(field "$d" Description)" ] || fail "$(basename "$d"): no Description"
done
deps=$(field "$main" Depends)
echo "liftmpc Depends: $deps"
for lib in libfastrtps libfastcdr libc6 libstdc++6; do
  grep -q "$lib" <<<"$deps" || fail "liftmpc does not declare $lib (Depends: $deps)"
done
devdeps=$(field "$dev" Depends)
echo "liftmpc-dev Depends: $devdeps"
for p in libeigen3-dev libceres-dev nlohmann-json3-dev libfastrtps-dev libfastcdr-dev; do
  grep -q "$p" <<<"$devdeps" || fail "liftmpc-dev does not declare $p"
done
info=$(dpkg-deb -I "$main")
for s in postinst prerm postrm; do
  grep -Eq "^ +[0-9]+ bytes, +[0-9]+ lines +\* +$s " <<<"$info" || fail "liftmpc: no executable $s script:\n$info"
done

contents=$(dpkg-deb -c "$main" | awk '{print $NF}')
devcontents=$(dpkg-deb -c "$dev" | awk '{print $NF}')
has() { grep -qx "$2" <<<"$1" || fail "$3 lacks $2"; }
for f in ./usr/bin/liftmpc-service ./usr/bin/liftmpc-client ./usr/bin/liftmpc-fit ./usr/bin/liftmpc-bench \
         ./usr/lib/systemd/system/liftmpc-service.service \
         ./usr/share/liftmpc/examples/delta_robot.json ./usr/share/liftmpc/profiles/shm.xml \
         ./usr/share/liftmpc/examples/sdk/solver/main.cpp ./usr/share/liftmpc/sdk/client/main.cpp \
         ./usr/share/doc/liftmpc/LICENSE ./usr/share/doc/liftmpc/CHANGELOG.md ./usr/share/doc/liftmpc/README.md; do
  has "$contents" "$f" liftmpc
done
for f in ./usr/include/liftmpc/ocp_solver.hpp ./usr/include/liftmpc/client.hpp ./usr/include/liftmpc/version.hpp \
         ./usr/include/liftmpc/json.hpp ./usr/lib/libliftmpc_solver.a ./usr/lib/libliftmpc_client.a \
         ./usr/lib/cmake/liftmpc/liftmpcConfig.cmake ./usr/lib/cmake/liftmpc/liftmpc-solver-targets.cmake; do
  has "$devcontents" "$f" liftmpc-dev
done
if grep -q '^\./usr/include/\|\.a$' <<<"$contents"; then fail "liftmpc ships SDK files"; fi
if grep -q '^\./usr/bin/' <<<"$devcontents"; then fail "liftmpc-dev ships binaries"; fi

root="$out/root"
dpkg-deb -x "$main" "$root"
for b in liftmpc-service liftmpc-client liftmpc-fit liftmpc-bench; do
  v=$("$root/usr/bin/$b" --version) || fail "$b --version: exit code $?"
  [ "$v" = "$b $version" ] || fail "$b --version printed '$v', expected '$b $version'"
done
echo "unpacked binaries: --version ok"
if [ "$python" = with-python ]; then
  has "$contents" ./usr/lib/python3/dist-packages/liftmpc/__init__.py liftmpc
  grep -q '^\./usr/lib/python3/dist-packages/liftmpc/_core\..*\.so$' <<<"$contents" || fail "liftmpc lacks the Python module"
  grep -q python3-numpy <<<"$deps" || fail "liftmpc ships the Python module but does not depend on python3-numpy"
  v=$(cd "$out" && PYTHONPATH="$root/usr/lib/python3/dist-packages" /usr/bin/python3 -c 'import liftmpc; print(liftmpc.__version__)') ||
    fail "the unpacked Python module does not import"
  [ "$v" = "$version" ] || fail "liftmpc.__version__ is '$v'"
  echo "unpacked Python module: imports, version $v"
fi
if command -v systemd-analyze >/dev/null; then
  # The unit as shipped, with ExecStart pointing into the unpacked tree (verify checks
  # that the command exists and every key is known).
  sed "s|/usr/bin/liftmpc-service|$root/usr/bin/liftmpc-service|" "$root/usr/lib/systemd/system/liftmpc-service.service" \
    >"$out/liftmpc-service.service"
  if ! systemd-analyze verify "$out/liftmpc-service.service" >"$out/verify.log" 2>&1 || [ -s "$out/verify.log" ]; then
    cat "$out/verify.log" >&2
    fail "systemd-analyze verify liftmpc-service.service"
  fi
  echo "systemd-analyze verify: ok"
else
  echo "NOTE: systemd-analyze not installed: the unit's syntax was not verified"
fi

if ! apt-get install --simulate -q "$main" "$dev" >"$out/apt.log" 2>&1; then
  cat "$out/apt.log" >&2
  fail "apt-get install --simulate"
fi
grep -q "^Inst liftmpc " "$out/apt.log" || { cat "$out/apt.log" >&2; fail "apt would not install liftmpc"; }
grep -q "^Inst liftmpc-dev " "$out/apt.log" || { cat "$out/apt.log" >&2; fail "apt would not install liftmpc-dev"; }
echo "apt-get install --simulate: ok ($(grep -c '^Inst ' "$out/apt.log") packages)"
