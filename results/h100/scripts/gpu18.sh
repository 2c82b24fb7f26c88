#!/bin/bash
# Device call 18: whether settling (sph-bench --settle-ms) removes the slow state of the 3D grid
# (results/h100/slow_state/README.md: the timed batches ran at SM clocks of 345-885 MHz after the
# host-side gaps between entries), with nvidia-smi's per-second log throughout (call 15's monitor):
#   1. off, 1 s, 3 s: N = 4e6, one process each, ten repetitions of one load (call 15's
#      series_4m) with --settle-ms 0, the default (1000) and 3000 (80 s each);
#   2. the grid options at 1e6 again (call 15's blocks_1m) with the default settling: the list
#      layouts and the blocks compared without the slow state (80 s);
#   3. 1.6e7 on both APIs with the default settling (call 15's big, 140 s).
# Limits: 3 x 80 + 80 + 140 = 460 s. Each part's folder is packed on its own (off.tgz, s1.tgz,
# s3.tgz, blocks.tgz, big.tgz) as soon as the part ends.
#   carry: [".gl", "build-release"]
#   command: source .gl/prelude.sh && bash results/h100/scripts/gpu18.sh
set -u
here=$(dirname "$0")
W=/tmp/w18/off PACK=off EXTRA="--settle-ms 0" PARTS="series_4m" bash $here/gpu15.sh > /dev/null
W=/tmp/w18/s1 PACK=s1 PARTS="series_4m" bash $here/gpu15.sh > /dev/null
W=/tmp/w18/s3 PACK=s3 EXTRA="--settle-ms 3000" PARTS="series_4m" bash $here/gpu15.sh > /dev/null
W=/tmp/w18/blocks PACK=blocks PARTS="blocks_1m" bash $here/gpu15.sh > /dev/null
W=/tmp/w18/big PACK=big PARTS="big" bash $here/gpu15.sh > /dev/null
for d in off s1 s3 blocks big; do echo "== $d"; cat /tmp/w18/$d/summary.txt 2>/dev/null | cut -c1-400; done
