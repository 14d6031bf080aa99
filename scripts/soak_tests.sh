#!/usr/bin/env bash
# Soak the ROS tests: N runs of `pytest tests/ros` in a row from a fresh clone of this repository's
# HEAD, then 3 runs in a row while another process keeps one core busy. Stops at the first failure
# (its log is kept) and prints one line per run and a summary; exit status 0 only if all passed.
#
#   scripts/soak_tests.sh N [--keep]      (N defaults to 10)
#
# The clone shares this checkout's venv (MAGLEV_VENV, default .venv: the pinned wheels; building a
# new one costs about 90 s and changes nothing the tests see) and builds its own ros_ws.
# Every process it starts (the busy loop, pytest) is stopped by its pid on exit.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
N="${1:-10}"
KEEP="${2:-}"
BUSY_RUNS=3
export MAGLEV_VENV="${MAGLEV_VENV:-$ROOT/.venv}"
# A DDS domain of the soak's own, outside both the suite's default (1-100, by pid) and the private
# domains of demos and reproductions (101-200): a suite or a demo run beside the soak cannot join
# its graphs and turn a pass into a collision (seen once, 2026-12-21).
export MAGLEV_TEST_DOMAIN_ID="${MAGLEV_TEST_DOMAIN_ID:-$(( 201 + RANDOM % 30 ))}"
WORK="$(mktemp -d /tmp/maglev-soak.XXXXXX)"
HOG_PID=""
cleanup() {
  if [ -n "$HOG_PID" ]; then kill "$HOG_PID" 2>/dev/null || true; wait "$HOG_PID" 2>/dev/null || true; fi
  if [ "$KEEP" != "--keep" ]; then rm -rf "$WORK/clone"; fi
}
trap cleanup EXIT

git clone --quiet "$ROOT" "$WORK/clone"
echo "soak: $(git -C "$WORK/clone" rev-parse --short HEAD) on ROS_DOMAIN_ID $MAGLEV_TEST_DOMAIN_ID, logs in $WORK"
cd "$WORK/clone"
bash scripts/setup_env.sh >"$WORK/setup.log" 2>&1 || { echo "soak: set-up failed, see $WORK/setup.log"; exit 1; }
# shellcheck disable=SC1091
source scripts/env.sh

run() {  # run LABEL: one pass of tests/ros, one line of result
  local label="$1" log="$WORK/$1.log" started rc
  started=$(date +%s)
  set +e
  python -m pytest -q tests/ros >"$log" 2>&1
  rc=$?
  set -e
  echo "soak: $label: $(tail -n 1 "$log") ($(( $(date +%s) - started )) s)"
  if [ "$rc" != 0 ]; then
    echo "soak: FAILED at $label; log kept in $log"
    KEEP=--keep
    exit 1
  fi
}

for i in $(seq "$N"); do run "quiet-$i"; done
python3 -c 'while True: pass' &
HOG_PID=$!
for i in $(seq "$BUSY_RUNS"); do run "busy-core-$i"; done
echo "soak: $N quiet runs and $BUSY_RUNS runs with one core busy passed"
