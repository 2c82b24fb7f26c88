#!/bin/bash
# Device call 7: the gate-speed sweep of the Martin & Moyce dam break, then the validation
# studies that have software results only, then the cross-backend and gate tests; everything is
# packed into one archive after each part so that whatever finished comes back.
set -u
W=/tmp/w; mkdir -p $W/gate $W/validation
S=build-release/cli/sph
pack() { tar czf $OUT/all.tgz -C /tmp w; }
{ date; nvidia-smi --query-gpu=name,driver_version,clocks.sm --format=csv,noheader; } > $W/device.txt
v=(--variant "no_gate:wall_model=mirror_no_slip")
for g in ${GATES:-4 8 12 16 24 32}; do v+=(--variant "gate_$g:wall_model=mirror_no_slip;gate_speed=$g"); done
timeout 150 $S validate dam-break --backend vulkan -n ${DAM_N:-5000,20000,80000} --set neighbor=grid "${v[@]}" \
  --out $W/gate > $W/gate/log.txt 2>&1; echo "dam-break exit $?" >> $W/gate/log.txt
pack
for s in ${SPH_STUDIES:-hydrostatic agreement stress long-run cost}; do
  scripts/validate.sh --profile gpu --out $W/validation --sph $S $s >> $W/validate.log 2>&1
  cp $W/validation/validate_summary.txt $W/validate_summary_$s.txt 2>/dev/null
  pack; date >> $W/device.txt
done
if [ -n "${TESTS:-}" ]; then
  timeout 120 build-release/tests/sph-tests --gtest_filter="$TESTS" > $W/tests.log 2>&1; echo "tests exit $?" >> $W/tests.log
  pack
fi
tail -5 $W/gate/log.txt; cat $W/validate_summary_*.txt 2>/dev/null; tail -3 $W/tests.log 2>/dev/null; date
