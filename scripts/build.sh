#!/usr/bin/env bash
# Configures and builds one CMake preset (default: release). Idempotent: an up-to-date tree
# rebuilds nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-release}
[ -f "build-$preset/build.ninja" ] || cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -- -j"$(nproc)" | grep -vE '^\[[0-9]+/[0-9]+\] ' || true
[ "${PIPESTATUS[0]}" -eq 0 ]
