#!/bin/bash
# Device call: gl_memory=vulkan (backend_opengl/README.md). At 1.6e7 the 3D grid's streaming
# passes (integrate, grid_scatter) took 2x on OpenGL what they took on Vulkan, whatever the kernel
# source or buffer flags; up to 3.5e6 they were within 6-22 %. gl_memory=vulkan runs the same GL
# program on storage that Vulkan allocated (device-local, the GL context's device matched by
# UUID) and GL imported: if OpenGL then streams at Vulkan's rate, the gap is the GL driver's
# buffer allocation, not GL's execution.
#   1. probe: one short sph run with the import, under --validate (does the import work on this
#      driver at all, and which line refuses it if not; 30 s).
#   2. big_16m: the 3D grid at 1.6e7, per pass, Vulkan and OpenGL, OpenGL also with
#      gl_memory=vulkan and with gl_memory=vulkan from GLSL source (4 entries, ~35 s each).
#   3. mid_3m5: the same at 3.5e6, where the APIs agreed: the import should change little there.
# Limits: 30 + 220 + 150 = 400 s. Each part is packed as soon as it ends (all_gl_memory.tgz).
#   carry: [".gl", "build-release"]
#   command: source .gl/prelude.sh && bash results/h100/scripts/gpu_gl_memory.sh
#   then: /usr/bin/python3 scripts/pass_report.py <files>/big_16m.json --out <dir>
# PARTS (optional): a subset of "probe big_16m mid_3m5"; N16M, N3M5 replace the counts.
set -u
source "$(dirname "$0")/libs.sh"
W=${W:-/tmp/w_gl_memory}; mkdir -p $W
B=${B:-build-release/bench/sph-bench}
N16M=${N16M:-16000000}; N3M5=${N3M5:-3500000}
pack() { tar czf $OUT/all_gl_memory.tgz -C $(dirname $W) $(basename $W); cp $W/summary.txt $W/progress.txt $OUT/ 2>/dev/null; }
log() { echo "== $(date +%T) $*" | tee -a $W/progress.txt; }
want() { [ -z "${PARTS:-}" ] || [[ " $PARTS " == *" $1 "* ]]; }
{ date; nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.mem,temperature.gpu,power.draw --format=csv 2>&1; git log --oneline -1; } > $W/device.txt
build-release/cli/sph devices >> $W/device.txt 2>&1
nvidia-smi dmon -s pucv -d 1 > $W/dmon.txt 2>&1 &
dmon=$!

if want probe; then
  log probe
  timeout --kill-after=5 30 build-release/cli/sph run --backend opengl --preset physical --scene dam_break_3d \
    --neighbour grid --particles 100000 --steps 20 --validate --tune gl_memory=vulkan > $W/probe.log 2>&1
  echo "exit $?" >> $W/probe.log
  sed 's/^/probe: /' $W/probe.log >> $W/summary.txt
  pack
fi

run() {  # name timeout args...
  local name=$1 limit=$2; shift 2
  want $name || return 0
  log "$name"
  timeout --kill-after=5 $limit $B --mode compute --preset physical --scene dam_break_3d --neighbour grid \
    --sweep particles "$@" --benchmark_out=$W/$name.json > $W/$name.log 2>&1
  echo "exit $?" >> $W/$name.log
  grep -E "^(vulkan|opengl)/|error" $W/$name.log | sed -E 's/ +/ /g' | cut -c1-400 >> $W/summary.txt
  pack
}

run big_16m 220 --backends vulkan,opengl -n $N16M --profile passes --benchmark_min_time=0.2 \
  --variant gl_memory=vulkan --variant gl_memory=vulkan,gl_source=glsl
run mid_3m5 150 --backends vulkan,opengl -n $N3M5 --profile passes --benchmark_min_time=0.2 \
  --variant gl_memory=vulkan --variant gl_memory=vulkan,gl_source=glsl
kill $dmon 2>/dev/null
nvidia-smi --query-gpu=clocks.sm,clocks.mem,temperature.gpu,power.draw --format=csv >> $W/device.txt 2>&1
date >> $W/device.txt
pack
cat $W/progress.txt; cut -c1-300 $W/summary.txt
