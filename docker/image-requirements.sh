#!/usr/bin/env bash
# Print the Python requirements the Docker image installs: requirements.txt without
# its ROS wheels (lines tagged ros-wheel: apt provides ROS there) and without the
# packages docker/requirements-ubuntu-24.04.txt pins for Ubuntu 24.04, then those pins.
#   docker/image-requirements.sh [REPO]    (default: the repository this script is in)
set -euo pipefail
repo="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
overrides="$repo/docker/requirements-ubuntu-24.04.txt"
names="$(grep -oE '^[A-Za-z0-9_.-]+' "$overrides" | paste -sd'|')"
grep -v 'ros-wheel' "$repo/requirements.txt" | grep -viE "^(${names})[[:space:]]*([=<>!~;]|$)"
echo "# --- Ubuntu 24.04 pins (docker/requirements-ubuntu-24.04.txt) ---"
grep -E '^[A-Za-z0-9_.-]+' "$overrides"
