#!/usr/bin/env bash
# Set up (idempotent, see scripts/setup.sh) and run the main job.
#   scripts/run.sh [main-job options]
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
bash scripts/setup.sh
# shellcheck disable=SC1091
source env.bash
exec python -m push_bringup.main_job "$@"
