#!/bin/bash
# Device call 1: devices, the paper's default studies (Table I + Fig. 1, compute + frame, both APIs),
# the brute_tiled/grid crossover, the Vulkan-vs-OpenGL bitwise check.
set -u
B=build-release
L=$OUT/gpu1.log
exec > >(tee -a $L) 2>&1
date; nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv
$B/cli/sph devices --json $OUT/devices.json
echo "== cross-backend"; timeout 60 $B/tests/sph-tests --gtest_filter='Scenes/CrossBackendTest*' 2>&1 | grep -E "bitwise|OK|FAIL|PASS|max" | head -20
echo "== Table I"; time timeout 200 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --benchmark_repetitions=3 --benchmark_out=$OUT/table1.json 2>&1 | grep -vE "^sph-bench: \[" | tail -60
echo "== Fig. 1"; time timeout 160 $B/bench/sph-bench --sweep workgroup --backends vulkan,opengl --benchmark_repetitions=3 --benchmark_out=$OUT/fig1.json 2>&1 | grep -vE "^sph-bench: \[" | tail -60
echo "== crossover"; time timeout 110 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --preset paper --scene dam_break -n 250,500,1000,2000,4000,8000,16000 --neighbour brute_tiled,grid --mode compute --benchmark_min_time=0.2 --benchmark_out=$OUT/neighbour_crossover.json 2>&1 | grep -vE "^sph-bench: \[" | tail -40
date
