#!/usr/bin/env bash
# The measurements of README.md on the software drivers (lavapipe; the CPU reference beside it):
# the hydrostatic study's three p = 0 starts (gravity from the start, the gravity ramp, the ramp
# damped while it lasts), the settled column cut to 1 ms (only the ringing objects count here).
# The runs at alpha A give --settle-alpha and --ringing-damping-alpha A and no velocity damping
# (--ringing-damping-rate 0: they were made before the velocity damping existed, when the damped
# ramp raised the viscosity only; the commits that made them, before the damping had its own
# option, took the damping's alpha from --settle-alpha). Run from the repository root after a
# release build:
#   bash results/validation/software/ringing_damped/run.sh [PART...]
# PART: vulkan_2d (2D N = 10000 on lavapipe, alpha 1 and 3), cpu_2d (the same on the CPU
# reference at N = 5000 and 10000), cpu_3d (3D N = 1000 at alpha 1 and 3, N = 20000 at 3; CPU
# reference), bound_2d (2D N = 10000, the viscosity's e-foldings' alpha held to the viscous
# bound, 1.1: the default before the velocity damping; the CPU reference), efolds_2d (the same at
# the four e-foldings' alpha 14.1, uncapped: lavapipe and the CPU reference), drag_2d (2D
# N = 10000, the default now: the velocity damping of four e-foldings, the CPU reference).
set -eu
sph=${SPH:-build-release/cli/sph}
out=${OUT:-results/validation/software/ringing_damped}
parts=${*:-vulkan_2d cpu_2d cpu_3d bound_2d efolds_2d drag_2d}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
hydro() { "$sph" validate hydrostatic --set neighbor=grid --settle-time 0.001 --hold-time 0.001 "$@"; }
# The viscosity alone while the ramp lasts (no velocity damping).
viscous() { hydro --ringing-damping-rate 0 "$@"; }
for part in $parts; do
  case $part in
    vulkan_2d)
      for A in 1 3; do
        viscous --backend vulkan --scenes hydrostatic -n 10000 --settle-alpha $A --ringing-damping-alpha $A \
          --out "$out/vulkan_2d_n10000_a$A"
      done ;;
    cpu_2d)
      for N in 5000 10000; do
        for A in 1 3; do
          viscous --backend cpu --scenes hydrostatic -n $N --settle-alpha $A --ringing-damping-alpha $A \
            --out "$out/cpu_2d_n${N}_a$A"
        done
      done ;;
    cpu_3d)
      for A in 1 3; do
        viscous --backend cpu --scenes hydrostatic_3d -n 1000 --settle-alpha $A --ringing-damping-alpha $A \
          --out "$out/cpu_3d_n1000_a$A"
      done
      viscous --backend cpu --scenes hydrostatic_3d -n 20000 --settle-alpha 3 --ringing-damping-alpha 3 \
        --out "$out/cpu_3d_n20000_a3" ;;
    bound_2d)
      viscous --backend cpu --scenes hydrostatic -n 10000 --settle-alpha 1 --ringing-damping-alpha efolds \
        --out "$out/cpu_2d_n10000_a1.1" ;;
    drag_2d)
      hydro --backend cpu --scenes hydrostatic -n 10000 --settle-alpha 1 --out "$out/cpu_2d_n10000_drag" ;;
    efolds_2d)
      # The four e-foldings' alpha uncapped (the default before the viscous bound).
      for B in cpu vulkan; do
        viscous --backend $B --scenes hydrostatic -n 10000 --settle-alpha 1 --ringing-damping-alpha 14.06505995 \
          --out "$out/${B}_2d_n10000_a14.1"
      done ;;
    *) echo "run.sh: unknown part '$part'" >&2; exit 2 ;;
  esac
done
