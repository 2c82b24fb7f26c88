#!/bin/bash
# Device call 14: the two questions of this round in one short call, for a session with little
# device time left: gpu10.sh's short part (PARTS=mini: the 3D grid at 1e6 and the paper brute
# force at 60000 with the key isolating experiments, three processes at 4e6; ~130 s) and
# gpu13.sh's grid options at 1e6, 1.6e7 and 4e6 (~360 s). Each script packs its own folder into
# $OUT after every part (all10.tgz, all13.tgz), so a call cut short still returns what it measured.
#   carry: [".gl", "build-release"]
#   command: source .gl/prelude.sh && bash results/h100/scripts/gpu14.sh
#   PARTS10, PARTS13 (optional) replace the parts of each script.
set -u
here=$(dirname "$0")
PARTS=${PARTS10:-mini} bash "$here/gpu10.sh"
PARTS=${PARTS13:-"opt_1m opt_16m opt_4m"} bash "$here/gpu13.sh"
