#!/bin/bash
# Device call 24, one call for both of its halves: the SPIR-V forms (gpu24_spirv.sh, 325 s of
# limits), then the p = 0 column with and without the gravity ramp (gpu24_ramp.sh, 170 s). Each
# half packs its own file after every part (spirv24.tgz, ramp24.tgz), so a call cut short keeps
# what finished.
#   carry: [".gl", "build-release/bench/sph-bench", "build-release/cli/sph"]
#   command: source .gl/prelude.sh && bash results/h100/scripts/gpu24.sh
# HALVES (optional): "spirv", "ramp" or both (the default); each half's own variables pass through.
set -u
here=$(dirname "$0")
for half in ${HALVES:-spirv ramp}; do
  echo "== $(date +%T) gpu24_$half.sh"
  bash "$here/gpu24_$half.sh"
done
