#!/usr/bin/env bash
# The main job: installs what is missing, builds Release, runs the default studies (the paper's
# Table I particle-count sweep and Fig. 1 work-group sweep, compute and frame mode, on every
# GPU-API backend with a device here) and writes the report.
#   out/bench.json                 Google Benchmark JSON (written atomically)
#   out/report/report.md, *.png    tables and plots (scripts/report.py)
# Arguments go to sph-bench, e.g. --backends vulkan, --benchmark_repetitions=5, or a smaller
# study (--sweep particles --counts 5000,10000). SPH_BENCH_REPETITIONS sets the repetitions
# (default 3; the report takes their median). On software drivers (no GPU) every number is a CPU
# number and the full study takes long: the progress lines on stderr give an estimate.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh release
# Mesa's Vulkan WSI warns without a runtime dir; give it a private one.
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
mkdir -p out
build-release/bench/sph-bench --benchmark_repetitions="${SPH_BENCH_REPETITIONS:-3}" \
  --benchmark_out=out/bench.json "$@"
/usr/bin/python3 scripts/report.py out/bench.json --out out/report
echo "run.sh: results in out/bench.json, report in out/report/report.md" >&2
