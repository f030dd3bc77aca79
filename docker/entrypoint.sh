#!/usr/bin/env bash
# Source ROS, the venv and the workspace, then run the command.
set -e
source /opt/ros/jazzy/setup.bash
source /opt/push/venv/bin/activate
source /opt/push/ros2_ws/install/setup.bash
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
exec "$@"
