#!/usr/bin/env bash
# Set up the environment and run the main job: regenerate the paper's tables (both studies).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL="${MUJOCO_GL:-egl}"
exec .venv/bin/graspbench "$@"
