# Source this (bash) to get the project's ROS 2 environment: venv first on PATH, AMENT_PREFIX_PATH,
# and the workspace overlay. Used by bin/maglev, the Makefile and .ci/run.
_maglev_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_maglev_venv="${MAGLEV_VENV:-$_maglev_root/.venv}"
export PATH="$_maglev_venv/bin:$PATH"
export AMENT_PREFIX_PATH="$_maglev_venv"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export MPLBACKEND="${MPLBACKEND:-Agg}"
_maglev_had_u=0; case $- in *u*) _maglev_had_u=1; set +u;; esac
# shellcheck disable=SC1091
source "$_maglev_root/ros_ws/install/setup.bash"
[ "$_maglev_had_u" = 1 ] && set -u
unset _maglev_had_u
