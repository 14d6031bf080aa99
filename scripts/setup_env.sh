#!/usr/bin/env bash
# One-time (and idempotent) set-up: venv from exact pins, cmake fix-up of the ROS wheels,
# colcon build of ros_ws. Each stage is skipped when its inputs have not changed.
# Usage: scripts/setup_env.sh            (VENV defaults to .venv at the repo root)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${MAGLEV_VENV:-$ROOT/.venv}"
PY="${PYTHON:-python3}"
STAMPS="$VENV/.maglev-stamps"

hash_of() { cat "$@" 2>/dev/null | sha256sum | cut -c1-16; }
say() { echo "[setup] $*" >&2; }

# 1. venv from requirements/lock.txt
want_venv=$(hash_of "$ROOT/requirements/lock.txt")
if [ ! -x "$VENV/bin/python" ] || [ "$(cat "$STAMPS/venv" 2>/dev/null)" != "$want_venv" ]; then
  say "creating venv $VENV from requirements/lock.txt (about a minute)"
  "$PY" -m venv "$VENV"
  "$VENV/bin/pip" install --quiet --disable-pip-version-check -r "$ROOT/requirements/lock.txt"
  mkdir -p "$STAMPS"; echo "$want_venv" > "$STAMPS/venv"; rm -f "$STAMPS/fixup" "$STAMPS/build"
fi

# 2. The wheels' *__rosidl_generator_pyExport.cmake carry the wheel builder's include paths;
#    point them at this venv's Python and numpy headers or rosidl's generate step fails.
if [ ! -f "$STAMPS/fixup" ]; then
  say "rewriting wheel cmake include paths for this venv"
  "$VENV/bin/python" "$ROOT/scripts/fixup_rosidl_cmake.py" "$VENV"
  touch "$STAMPS/fixup"
fi

# 3. colcon build of the workspace (symlinked Python so source edits need no rebuild).
# Inputs of the build: interface and build files and the installed data files (launch, config,
# foxglove layouts; by content: setup.py lists them when it runs) and the top-level entries of each
# package (by name: symlink-install links those, so a new module dir needs a rebuild, a new file in one not).
want_build=$(cd "$ROOT/ros_ws/src" && {
  find . -type f \( -name '*.msg' -o -name '*.srv' -o -name '*.action' -o -name CMakeLists.txt \
    -o -name package.xml -o -name setup.py -o -name setup.cfg -o -path '*/launch/*' -o -path '*/config/*' \
    -o -path '*/foxglove/*' \) \
    -not -path '*/__pycache__/*' | sort | xargs sha256sum
  find . -mindepth 1 -maxdepth 2 -not -name __pycache__ | sort
} | sha256sum | cut -c1-16)
if [ ! -f "$ROOT/ros_ws/install/setup.bash" ] || [ "$(cat "$STAMPS/build" 2>/dev/null)" != "$want_build" ]; then
  say "colcon build of ros_ws (about 20 s)"
  export AMENT_PREFIX_PATH="$VENV" PATH="$VENV/bin:$PATH"
  unset CMAKE_PREFIX_PATH
  (cd "$ROOT/ros_ws" && colcon --log-base log build --symlink-install --cmake-force-configure \
     --event-handlers console_cohesion- status- summary+ \
     --cmake-args -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF >&2)
  echo "$want_build" > "$STAMPS/build"
fi
