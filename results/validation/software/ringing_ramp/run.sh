#!/usr/bin/env bash
# The measurements of README.md on the software drivers (lavapipe; the CPU reference beside it):
# the hydrostatic study's p = 0 start with and without the gravity ramp, the ramp's length swept
# in periods 4H/c. Run from the repository root after a release build:
#   bash results/validation/software/ringing_ramp/run.sh [PART...]
# PART: sweep (2D N = 800, 3D N = 1000, Vulkan with deterministic=true and the CPU reference),
# repeats (3D N = 1000, ramps of 4 and 8 periods, three runs each without deterministic=true: the
# run-to-run spread), fine (2D N = 3200), finest (2D N = 10000 at the default 8 periods, the
# settled column cut short to 1 ms: only its ringing objects count), finest_ramps (the same on the
# CPU reference at 4, 8 and 9.5 periods, and 16 periods in a 2 s run), spread (a ramped and an
# unramped 2D N = 10000 run's states every 200 steps to t = 0.17 s, CPU reference, summarised by
# spread.py: how far the column moves sideways and its kinetic energy). OUT (default this folder)
# receives one folder per run, each with the study's hydrostatic.json.
set -eu
sph=${SPH:-build-release/cli/sph}
out=${OUT:-results/validation/software/ringing_ramp}
parts=${*:-sweep repeats fine finest finest_ramps spread}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
hydro() { "$sph" validate hydrostatic --settle-alpha 1 --set neighbor=grid "$@"; }
for part in $parts; do
  case $part in
    sweep)
      for P in 0.5 1 1.5 2 4 8; do
        hydro --backend vulkan --scenes hydrostatic,hydrostatic_3d -n 800,1000 --set deterministic=true \
          --ringing-ramp-periods $P --out "$out/vulkan_p$P"
        hydro --backend cpu --scenes hydrostatic,hydrostatic_3d -n 800,1000 --ringing-ramp-periods $P --out "$out/cpu_p$P"
      done ;;
    repeats)
      for P in 4 8; do
        for r in 1 2 3; do
          hydro --backend vulkan --scenes hydrostatic_3d -n 1000 --ringing-ramp-periods $P --out "$out/vulkan_3d_p${P}_run$r"
        done
      done ;;
    fine)
      for P in 1 2 4 8; do
        hydro --backend vulkan --scenes hydrostatic -n 3200 --set deterministic=true --ringing-ramp-periods $P \
          --out "$out/vulkan_n3200_p$P"
      done ;;
    finest)
      hydro --backend vulkan --scenes hydrostatic -n 10000 --set deterministic=true --settle-time 0.001 \
        --hold-time 0.001 --out "$out/vulkan_n10000_p8" ;;
    finest_ramps)
      for P in 4 8 9.5; do
        hydro --backend cpu --scenes hydrostatic -n 10000 --settle-time 0.001 --hold-time 0.001 --ringing-ramp-periods $P \
          --out "$out/cpu_n10000_p$P"
      done
      hydro --backend cpu --scenes hydrostatic -n 10000 --settle-time 0.001 --hold-time 0.001 --ringing-ramp-periods 16 \
        --ringing-time 2 --out "$out/cpu_n10000_p16_t2" ;;
    spread)
      series=$(mktemp -d)
      for ramp in 0 0.7087418437; do
        "$sph" run --backend cpu --preset physical --scene hydrostatic -n 10000 --set neighbor=grid \
          --set gravity_ramp=$ramp --steps 1200 --series "$series/ramp$ramp" --dump-every 200 > /dev/null
        python3 "$(dirname "$0")/spread.py" "$series/ramp$ramp" > "$out/spread_n10000_ramp$ramp.txt"
      done
      rm -rf "$series" ;;
    *) echo "run.sh: unknown part '$part'" >&2; exit 2 ;;
  esac
done
