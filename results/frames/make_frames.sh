#!/usr/bin/env bash
# Regenerates the frames of this folder: both paper test cases (cube drop, dam break) at N = 20000
# in the paper's look from both APIs, and a 3D dam break seen by the orbit camera.
# Usage: results/frames/make_frames.sh [BUILD_DIR]   (default build-release)
# The grid neighbour search computes the same sums as the paper's brute force (to float
# rounding) and is what makes N = 20000 affordable on a software driver; `deterministic` orders
# each cell's particles, so the two APIs step bitwise alike where the drivers do.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
sph=${1:-build-release}/cli/sph
for backend in vulkan opengl; do
  for scene in cube_drop dam_break; do
    # exit code 3: the blow-up detector flagged the run (see README.md); the frames are kept
    "$sph" render --backend "$backend" --validate --preset paper --scene "$scene" --particles 20000 \
      --neighbour grid --set deterministic=true --steps 400 --every 100 --keep-going \
      --frames "$here" --prefix "${scene}_${backend}_" || [ $? -eq 3 ]
  done
  "$sph" render --backend "$backend" --validate --preset physical --scene dam_break_3d --particles 20000 \
    --neighbour grid --set deterministic=true --steps 800 --every 800 --keep-going --color speed --round \
    --point-size 3 --size 1000x800 --frames "$here" --prefix "dam_break_3d_${backend}_" || [ $? -eq 3 ]
done
