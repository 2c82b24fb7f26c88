#!/usr/bin/env bash
# The main job: installs what is missing, builds Release, runs the default studies and writes the
# report.
#   out/bench.json                 Google Benchmark JSON (written atomically)
#   out/bench_workgroup.json       the reduced study's work-group sweep (software drivers only)
#   out/report/report.md, *.png    tables and plots (scripts/report.py)
#
# With no arguments:
#   - on a GPU (a Vulkan or OpenGL device that is not a software driver): the paper's studies
#     (Table I's particle-count sweep N = 5000..60000 and Fig. 1's work-group sweep, compute and
#     frame mode, every GPU-API backend with a device), SPH_BENCH_REPETITIONS repetitions (default 3);
#   - where the only devices are software drivers (lavapipe, llvmpipe: CPU numbers): a reduced
#     study that ends in a few minutes on 2 cores (the full one takes hours there): Table I's shape
#     at N = 1000, 2000, 5000, 10000 and Fig. 1's at N = 2000, one repetition. `scripts/run.sh --full`
#     runs the paper's full studies anyway.
# Other arguments go to sph-bench as they are and choose the study, e.g. --backends vulkan,
# --benchmark_repetitions=5, or --sweep particles --counts 5000,10000.
set -euo pipefail
cd "$(dirname "$0")/.."
full=0
if [ "${1:-}" = "--full" ]; then
  full=1
  shift
fi
scripts/setup.sh
scripts/build.sh release
# Mesa's Vulkan WSI warns without a runtime dir; give it a private one.
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
mkdir -p out
bench=build-release/bench/sph-bench
repetitions=${SPH_BENCH_REPETITIONS:-3}

# Whether any Vulkan or OpenGL device here is a real GPU (sph devices --json marks software drivers).
has_gpu() {
  build-release/cli/sph devices --json - 2>/dev/null | /usr/bin/python3 -c '
import json, sys
devices = json.load(sys.stdin)
sys.exit(0 if any(d.get("api") != "cpu" and not d.get("software", True) for d in devices) else 1)'
}

rm -f out/bench_workgroup.json
if [ $# -eq 0 ] && [ $full -eq 0 ] && ! has_gpu; then
  echo "run.sh: no GPU here, only software drivers (lavapipe, llvmpipe: every number is a CPU number)." >&2
  echo "run.sh: running a reduced study (Table I's shape at N = 1000, 2000, 5000, 10000 and Fig. 1's at N = 2000," \
       "one repetition; a few minutes on 2 cores). The paper's full study takes hours here:" \
       "scripts/run.sh --full" >&2
  "$bench" --sweep particles --counts 1000,2000,5000,10000 --mode compute,frame --benchmark_min_time=0.2 \
    --benchmark_out=out/bench.json
  "$bench" --sweep workgroup --particles 2000 --wg 16,32,64,128,256,512,1024 --mode compute --benchmark_min_time=0.2 \
    --benchmark_out=out/bench_workgroup.json
  /usr/bin/python3 scripts/report.py out/bench.json out/bench_workgroup.json --out out/report
  echo "run.sh: reduced study (software drivers): results in out/bench.json and out/bench_workgroup.json," \
       "report in out/report/report.md" >&2
  exit 0
fi
if [ $# -eq 0 ] && [ $full -eq 1 ] && ! has_gpu; then
  echo "run.sh: the paper's full study on software drivers: hours on 2 cores (the progress lines give an estimate)" >&2
fi
"$bench" --benchmark_repetitions="$repetitions" --benchmark_out=out/bench.json "$@"
/usr/bin/python3 scripts/report.py out/bench.json --out out/report
echo "run.sh: results in out/bench.json, report in out/report/report.md" >&2
