#!/bin/bash
# Device call 2: neighbour modes at Table I's counts, 3D grid at 1e5..16e6, viscosity-free saving.
set -u
B=build-release
L=$OUT/gpu2.log
exec > >(tee -a $L) 2>&1
date
echo "== neighbour modes, paper 2D"; time timeout 170 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --preset paper --scene dam_break -n 5000,10000,20000,30000,40000,50000,60000 --neighbour brute,brute_tiled,grid --mode compute --benchmark_min_time=0.3 --benchmark_out=$OUT/neighbour_paper_2d.json 2>&1 | grep -vE "^sph-bench: \[" | tail -50
echo "== 3D grid growth"; time timeout 150 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --preset physical --scene dam_break_3d -n 100000,200000,400000,1000000,2000000,4000000 --neighbour grid --mode compute --benchmark_min_time=0.3 --benchmark_out=$OUT/grid_3d_small.json 2>&1 | grep -vE "^sph-bench: \[" | tail -30
time timeout 150 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --preset physical --scene dam_break_3d -n 8000000,16000000 --neighbour grid --mode compute --benchmark_min_time=0.3 --benchmark_out=$OUT/grid_3d_big.json 2>&1 | grep -vE "^sph-bench: \[" | tail -20
echo "== viscosity-free"; for V in default 0; do S=; [ $V = 0 ] && S="--set viscosity=0"
  timeout 60 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --preset physical --scene dam_break_3d -n 1000000 --neighbour grid --mode compute $S --benchmark_min_time=0.3 --benchmark_out=$OUT/visc_3d_$V.json 2>&1 | grep -vE "^sph-bench: \[" | tail -8
  timeout 60 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --preset paper --scene dam_break -n 60000 --neighbour brute_tiled,grid --mode compute $S --benchmark_min_time=0.3 --benchmark_out=$OUT/visc_paper_$V.json 2>&1 | grep -vE "^sph-bench: \[" | tail -8
done
date
