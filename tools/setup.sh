#!/usr/bin/env bash
# Set up the workspace from nothing: a venv in .venv, the pinned requirements, the ROS wheels' CMake
# repair, `colcon build` of ros_ws, and the model kernels' numba cache. Idempotent: a second run with
# nothing changed reinstalls nothing.
#
# ROS source: the PyPI wheels by default. With WRIST_ROS=system a ROS 2 Jazzy under /opt/ros/jazzy is used
# instead: the venv sees the system site-packages, the ROS pins are skipped and no CMake repair is done.
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# WRIST_VENV relocates the venv (the set-up tests use a scratch one).
venv="${WRIST_VENV:-$repo/.venv}"
ros_source=${WRIST_ROS:-wheels}

fail() { echo "setup: ERROR: $*" >&2; exit 1; }
say() { echo "setup: $*"; }

# 1. What the machine must already have.
command -v python3 >/dev/null || fail "python3 not found. Install Python 3.11 or 3.12 (Debian/Ubuntu: apt-get install python3)."
py_version=$(python3 -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
case "$py_version" in
  3.11|3.12) ;;
  *) fail "python3 is $py_version; the ROS 2 Jazzy wheels exist for Python 3.11 and 3.12 only." ;;
esac
command -v cc >/dev/null || command -v gcc >/dev/null || fail "no C compiler (cc/gcc) found; it builds the message package. Install it: apt-get install build-essential"
command -v c++ >/dev/null || command -v g++ >/dev/null || fail "no C++ compiler (c++/g++) found. Install it: apt-get install build-essential"
command -v cmake >/dev/null || fail "cmake not found; it builds the message package. Install it: apt-get install cmake"
if [ "$ros_source" = system ]; then
  [ -f /opt/ros/jazzy/setup.bash ] || fail "WRIST_ROS=system but /opt/ros/jazzy/setup.bash does not exist."
elif [ "$ros_source" != wheels ]; then
  fail "WRIST_ROS must be 'wheels' (the default) or 'system', not '$ros_source'."
fi

# 2. The virtual environment.
if [ ! -x "$venv/bin/python" ]; then
  say "creating the virtual environment in .venv (ROS from $ros_source)"
  venv_flags=()
  [ "$ros_source" = system ] && venv_flags+=(--system-site-packages)
  if ! python3 -m venv "${venv_flags[@]}" "$venv" 2>/tmp/wrist-venv-error.$$; then
    rm -rf "$venv"
    cat /tmp/wrist-venv-error.$$ >&2; rm -f /tmp/wrist-venv-error.$$
    fail "python3 -m venv failed: the venv module or ensurepip is missing. Install it: apt-get install python${py_version}-venv (or python3-venv)"
  fi
  rm -f /tmp/wrist-venv-error.$$
fi

# 3. The pinned requirements, reinstalled only when requirements.txt changes.
stamp="$venv/.requirements.sha256"
wanted=$( (cat "$repo/requirements.txt"; echo "ros=$ros_source") | sha256sum | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" != "$wanted" ]; then
  say "installing the pinned requirements (requirements.txt) into .venv"
  reqs="$repo/requirements.txt"
  if [ "$ros_source" = system ]; then
    reqs=$(mktemp); grep -vE '^(ros-|rclpy|rcutils|rosidl|rmw|builtin|std_|sensor_|geometry_|trajectory_|diagnostic_|visualization_|nav_|shape_|stereo_|action|lifecycle_|rcl_|rosgraph|service_msgs|type_description|unique_identifier|ament|colcon|catkin)' "$repo/requirements.txt" > "$reqs"
  fi
  if ! "$venv/bin/python" -m pip install --disable-pip-version-check -q -r "$reqs" 2> >(grep -v "^WARNING: Location" >&2); then
    fail "pip could not install requirements.txt. Is PyPI reachable (network, proxy, PIP_INDEX_URL)? The error above names the package."
  fi
  echo "$wanted" > "$stamp"
else
  say "requirements up to date"
fi

# 4. Repair the exported CMake paths of the message wheels (not needed with a system ROS).
if [ "$ros_source" = wheels ]; then
  "$venv/bin/python" "$repo/tools/repair_ros_wheels.py"
fi

# 5. Build the workspace (colcon skips what is up to date).
# The ROS setup scripts read unset variables: relax nounset while sourcing them.
set +u
# shellcheck source=tools/env.sh
source "$repo/tools/env.sh"
set -u
mkdir -p "$repo/ros_ws/log"
say "colcon build of ros_ws"
cd "$repo/ros_ws"
flock /tmp/colcon.lock colcon build --symlink-install --event-handlers console_direct- summary- \
  --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$venv/bin/python" > "$repo/ros_ws/log/colcon-last.log" 2>&1 \
  || { tail -n 60 "$repo/ros_ws/log/colcon-last.log" >&2; fail "colcon build failed (full log: ros_ws/log/colcon-last.log)"; }

# 6. Fill numba's on-disk cache with the model's kernels (wrist_model/__pycache__ in the source tree, the one
# the nodes load), so that no process compiles them: tens of seconds the first time, about a second after.
say "numba kernel cache of wrist_model (compiles only what the cache lacks)"
# The environment was sourced before the first build, when install/ did not exist yet: source it again.
set +u
# shellcheck source=tools/env.sh
source "$repo/tools/env.sh"
set -u
"$venv/bin/python" -m wrist_model.warm_kernels \
  || echo "setup: WARNING: the wrist_model kernels did not compile (see above); the model runs on numpy" >&2
say "ready: the workspace is built in ros_ws/install"
