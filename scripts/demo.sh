#!/usr/bin/env bash
# The closed-loop demo (README's first command runs it after the build):
#   scripts/demo.sh BUILD_DIR [extra liftmpc-client closed-loop options...]
# Starts liftmpc-service in the background on a fixed domain with loopback-only
# transports, waits until it is ready, runs `liftmpc-client closed-loop --out out/`
# (the delta robot through 4 targets, 200 samples), stops the service with SIGINT
# and prints where the CSV and the PNG are. Non-interactive; cleans up on failure.
# Environment: LIFTMPC_DEMO_DOMAIN (default 77), LIFTMPC_DEMO_TRANSPORT (both|udp|shm,
# default both), LIFTMPC_DEMO_OUT (default out).
set -euo pipefail
build_dir="${1:-build}"
shift || true
domain="${LIFTMPC_DEMO_DOMAIN:-77}"
transport="${LIFTMPC_DEMO_TRANSPORT:-both}"
out_dir="${LIFTMPC_DEMO_OUT:-out}"

service_bin="$build_dir/service/liftmpc-service"
client_bin="$build_dir/client/liftmpc-client"
for b in "$service_bin" "$client_bin"; do
  if [ ! -x "$b" ]; then
    echo "[demo] error: $b not found: build first (./liftmpc.sh build)" >&2
    exit 1
  fi
done
mkdir -p "$out_dir"
service_log="$out_dir/service.log"

# Shared-memory segments that exist before we start: only newer ones are ours
# to clean if the service has to be killed.
shm_before="$(ls /dev/shm 2>/dev/null | grep '^\(sem\.\)\?fastrtps_' || true)"
service_pid=""

stop_service() {
  [ -n "$service_pid" ] || return 0
  if kill -0 "$service_pid" 2>/dev/null; then
    kill -INT "$service_pid" 2>/dev/null || true
    for _ in $(seq 1 100); do
      kill -0 "$service_pid" 2>/dev/null || break
      sleep 0.1
    done
    if kill -0 "$service_pid" 2>/dev/null; then
      echo "[demo] the service did not stop on SIGINT within 10 s: killing it" >&2
      kill -KILL "$service_pid" 2>/dev/null || true
      wait "$service_pid" 2>/dev/null || true
      # A killed Fast DDS process leaves its shared-memory files behind.
      for f in $(ls /dev/shm 2>/dev/null | grep '^\(sem\.\)\?fastrtps_' || true); do
        if ! grep -qx "$f" <<<"$shm_before"; then rm -f "/dev/shm/$f"; fi
      done
    fi
  fi
  wait "$service_pid" 2>/dev/null || true
  service_pid=""
}

on_exit() {
  local rc=$?
  stop_service
  if [ $rc -ne 0 ]; then
    echo "[demo] failed (exit code $rc); service log: $service_log" >&2
    tail -n 20 "$service_log" >&2 2>/dev/null || true
  fi
  exit $rc
}
trap on_exit EXIT
trap 'exit 130' INT TERM

echo "[demo] starting liftmpc-service on domain $domain (transport $transport, loopback only)"
"$service_bin" --domain "$domain" --transport "$transport" --stats-period 0 >"$service_log" 2>&1 &
service_pid=$!

# Ready when it logs so (it logs after its participant and endpoints exist).
for _ in $(seq 1 300); do
  if grep -q "ready" "$service_log" 2>/dev/null; then break; fi
  if ! kill -0 "$service_pid" 2>/dev/null; then
    echo "[demo] liftmpc-service exited during start-up:" >&2
    cat "$service_log" >&2
    exit 1
  fi
  sleep 0.1
done
if ! grep -q "ready" "$service_log"; then
  echo "[demo] liftmpc-service did not become ready within 30 s" >&2
  exit 1
fi
echo "[demo] service ready (pid $service_pid); running the closed loop"

"$client_bin" --domain "$domain" --transport "$transport" --timeout-ms 30000 \
  closed-loop --out "$out_dir" "$@"

stop_service
echo "[demo] service stopped"
echo "[demo] CSV: $out_dir/closed_loop.csv"
if [ -f "$out_dir/closed_loop.png" ]; then
  echo "[demo] PNG: $out_dir/closed_loop.png"
else
  echo "[demo] PNG: not written (--no-plot, or gnuplot missing: see the closed-loop output above)"
fi
