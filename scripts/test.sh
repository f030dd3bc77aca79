#!/usr/bin/env bash
# Set up (idempotent, see scripts/setup.sh; with the optional Ray backend, whose tests
# are part of the suite) and run the whole test suite.
#   scripts/test.sh                 # everything
#   scripts/test.sh tests/sim -x    # extra arguments go to pytest
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
bash scripts/setup.sh --with-ray
# shellcheck disable=SC1091
source env.bash
export PUSH_TEST_LOG_DIR="${PUSH_TEST_LOG_DIR:-$repo/ros2_ws/log/tests}"
exec python -m pytest "$@"
