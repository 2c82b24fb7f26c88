#!/usr/bin/env bash
# The main job: installs what is missing, builds Release and runs the default study on the best
# device present (software drivers when there is no GPU).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh release
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
mkdir -p out
build-release/cli/sph run --backend cpu --preset paper --scene dam_break --particles 2000 \
  --steps 200 --json out/run.json --dump out/state.csv "$@"
