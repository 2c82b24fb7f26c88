#!/usr/bin/env bash
# Installs what is missing, builds and runs every test (on Mesa's software drivers when no GPU is
# present). Usage: scripts/test.sh [preset] [extra ctest arguments]; preset: release (default),
# debug or asan.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
preset=${1:-release}
shift || true
scripts/build.sh "$preset"
# Mesa's Vulkan WSI warns without a runtime dir; give it a private one.
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
ctest --preset "$preset" -j"$(nproc)" "$@"
