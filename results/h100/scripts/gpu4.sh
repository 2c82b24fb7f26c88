#!/bin/bash
# Device call 4: brute_tiled's threads per particle (tile_split) before/after in one run, new build
# (build-release at the tile_split commit); the 3D grid's erratic time at 4e6 (repeats, deterministic, clocks).
set -u
B=build-release
L=$OUT/gpu4.log
exec > >(tee -a $L) 2>&1
date; git log --oneline -1
echo "== brute_tiled split sweep N=60000"
for WG in 128 256 512; do
  timeout 60 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --preset paper --scene dam_break -n 60000 --wg $WG --neighbour brute_tiled --mode compute --set tile_split=1 --benchmark_min_time=0.3 --benchmark_out=$OUT/split_wg${WG}_s1.json 2>&1 | grep -E "^(vulkan|opengl)/" | cut -c1-150
  for S in 2 4 8 16; do
    timeout 60 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --preset paper --scene dam_break -n 60000 --wg $WG --neighbour brute_tiled --mode compute --set tile_split=$S --benchmark_min_time=0.3 --benchmark_out=$OUT/split_wg${WG}_s$S.json 2>&1 | grep -E "^(vulkan|opengl)/" | cut -c1-150
  done
done
echo "== brute_tiled automatic split, Table I counts"
timeout 100 $B/bench/sph-bench --sweep particles --backends vulkan,opengl --preset paper --scene dam_break -n 5000,10000,20000,30000,40000,50000,60000 --neighbour brute_tiled --mode compute --benchmark_repetitions=3 --benchmark_report_aggregates_only=true --benchmark_out=$OUT/brute_tiled_auto.json 2>&1 | grep -E "_median " | cut -c1-150
echo "== grid 3D 4e6 repeats"
nvidia-smi --query-gpu=clocks.sm,clocks.mem,power.draw,clocks_throttle_reasons.active --format=csv
timeout 90 $B/bench/sph-bench --sweep particles --backends vulkan --preset physical --scene dam_break_3d -n 4000000 --neighbour grid --mode compute --benchmark_repetitions=5 --benchmark_min_time=0.2 --benchmark_out=$OUT/grid4m_repeats.json 2>&1 | grep -E "^vulkan/" | cut -c1-150
nvidia-smi --query-gpu=clocks.sm,clocks.mem,power.draw,clocks_throttle_reasons.active --format=csv
timeout 60 $B/bench/sph-bench --sweep particles --backends vulkan --preset physical --scene dam_break_3d -n 4000000 --neighbour grid --mode compute --set deterministic=true --benchmark_repetitions=3 --benchmark_min_time=0.2 --benchmark_out=$OUT/grid4m_det.json 2>&1 | grep -E "^vulkan/" | cut -c1-150
date
