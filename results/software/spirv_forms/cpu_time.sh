#!/bin/bash
# CPU time a step of the physical 3D grid dam break takes on lavapipe and llvmpipe in each SPIR-V
# form (the `spirv` tuning key): the whole process's user + system seconds (the drivers' threads
# included) for STEPS2 steps minus those for STEPS1 steps of the same load, divided by the
# difference, so the scene, the load and the compile cancel. The forms alternate within every
# round, so a change of the shared machine's load hits each alike. CPU numbers, not GPU numbers.
#   results/software/spirv_forms/cpu_time.sh > results/software/spirv_forms/cpu_time.txt
# N, STEPS1, STEPS2, ROUNDS and SPH (the sph binary) may be set.
set -eu
SPH=${SPH:-build-release/cli/sph}
N=${N:-20000}; STEPS1=${STEPS1:-5}; STEPS2=${STEPS2:-35}; ROUNDS=${ROUNDS:-3}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
cpu() {  # steps config form backend -> CPU seconds of the process
  /usr/bin/time -o $T -f "%U %S" $SPH run --backend $4 --preset physical --scene dam_break_3d -n $N \
    --neighbour grid $2 --steps $1 --tune spirv=$3 > /dev/null
  awk '{print $1 + $2}' $T
}
T=$(mktemp)
echo "# $(date -u +%F) $($SPH --version); N=$N, steps $STEPS1 and $STEPS2, $ROUNDS rounds; load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# backend config form round cpu_ms_per_step"
for round in $(seq $ROUNDS); do
  for backend in vulkan opengl; do
    for config in default list2; do
      [ $config = list2 ] && set_args="--set neighbour_list=on --set grid_prune=true --set grid_cell=2" || set_args=""
      for form in glslang optimized specialized; do
        a=$(cpu $STEPS1 "$set_args" $form $backend)
        b=$(cpu $STEPS2 "$set_args" $form $backend)
        echo "$backend $config $form $round $(awk -v a=$a -v b=$b -v d=$((STEPS2 - STEPS1)) 'BEGIN {printf "%.1f", 1000 * (b - a) / d}')"
      done
    done
  done
done
echo "# load $(cut -d' ' -f1-3 /proc/loadavg)"
