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
# Two tests a core: many wait on the software drivers' worker threads, on Xvfb or on a timeout,
# so one a core left the 2-core machine a third idle (bench/README.md, "CI"). SPH_TEST_JOBS
# overrides.
ctest --preset "$preset" -j"${SPH_TEST_JOBS:-$(( 2 * $(nproc) ))}" "$@"
