#!/bin/bash
# Device call 3: brute_tiled work-group sweep at N = 60000; the 3D grid's cost between 1e6 and 8e6 in finer steps.
set -u
B=build-release
L=$OUT/gpu3.log
exec > >(tee -a $L) 2>&1
date
echo "== brute_tiled wg sweep"; time timeout 120 $B/bench/sph-bench --sweep workgroup --backends vulkan,opengl --preset paper --scene dam_break -n 60000 --wg 32,64,128,256,512,1024 --neighbour brute_tiled --mode compute --benchmark_min_time=0.3 --benchmark_out=$OUT/brute_tiled_wg.json 2>&1 | grep -vE "^sph-bench: \[" | tail -16
echo "== 3D grid fine"; time timeout 200 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --preset physical --scene dam_break_3d -n 1000000,1500000,2000000,2500000,3000000,3500000,4000000,6000000 --neighbour grid --mode compute --benchmark_min_time=0.3 --benchmark_out=$OUT/grid_3d_fine.json 2>&1 | grep -vE "^sph-bench: \[" | tail -20
echo "== 3D grid wg at 4e6"; time timeout 100 $B/bench/sph-bench --sweep workgroup --backends vulkan --preset physical --scene dam_break_3d -n 4000000 --wg 64,128,256,512 --neighbour grid --mode compute --benchmark_min_time=0.3 --benchmark_out=$OUT/grid_3d_wg.json 2>&1 | grep -vE "^sph-bench: \[" | tail -8
nvidia-smi --query-gpu=clocks.sm,clocks.mem,temperature.gpu,power.draw --format=csv
date
