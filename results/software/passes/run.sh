#!/bin/bash
# The Vulkan/OpenGL comparison's per-pass measurement on Mesa's software drivers (lavapipe,
# llvmpipe): the configurations of results/h100/scripts/gpu10.sh at sizes a 2-core machine runs in
# minutes, every isolating experiment. CPU numbers; llvmpipe's GL timer gives no per-pass times.
# Run from the repository root: results/software/passes/run.sh [build folder]
set -eu
B=${1:-build-release}/bench/sph-bench
O=results/software/passes
GL="--variant gl_source=glsl --variant gl_barrier=all --variant gl_readback=direct --variant gl_flush=1 --variant gl_buffer=dynamic_copy"
VK="--variant vk_barrier=global --variant vk_memory=host --variant vk_steps_per_cb=1 --variant vk_robust=on"
COMMON="--backends vulkan,opengl --mode compute --profile passes --benchmark_min_time=0.2 --benchmark_repetitions=3"
$B $COMMON --sweep particles --preset paper --scene dam_break -n 2000 --neighbour brute,brute_tiled,grid $GL $VK \
  --benchmark_out=$O/paper_2d.json
$B $COMMON --sweep particles --preset physical --scene dam_break_3d -n 8000 --neighbour grid $GL $VK \
  --benchmark_out=$O/grid_3d.json
/usr/bin/python3 scripts/pass_report.py $O/paper_2d.json $O/grid_3d.json --out $O --link-prefix ""
