#!/usr/bin/env bash
# Configures and builds one CMake preset (default: release). Idempotent: an up-to-date tree
# rebuilds nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-release}
[ -f "build-$preset/build.ninja" ] || cmake --preset "$preset" >/dev/null
# The progress lines are dropped; the filter itself never fails, so under pipefail the pipeline's
# status is the build's (a build killed with nothing but progress lines printed is a failure too).
cmake --build --preset "$preset" -- -j"$(nproc)" | { grep -vE '^\[[0-9]+/[0-9]+\] ' || true; }
