#!/bin/bash
# Device call 6 (budget left for one short call): the validation studies that fit, one at a time,
# packed after each so that whatever finished comes back.
set -u
date; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
V=/tmp/validation; mkdir -p $V
for s in ${SPH_STUDIES:-dam-break stability}; do
  scripts/validate.sh --profile gpu --out $V --sph build-release/cli/sph $s >> $OUT/validate.log 2>&1
  cp $V/validate_summary.txt $OUT/validate_summary_$s.txt 2>/dev/null
  tar czf $OUT/validation.tgz -C /tmp validation
  date
done
tail -20 $OUT/validate.log
