#!/bin/bash
# Device call 5: the validation studies at the gpu profile (scripts/validate.sh), packed into one archive.
set -u
date; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
scripts/validate.sh --profile gpu --out $OUT/validation --sph build-release/cli/sph > $OUT/validate.log 2>&1
echo "validate.sh exit $?"
cp $OUT/validation/validate_summary.txt $OUT/ 2>/dev/null
tar czf $OUT/validation.tgz -C $OUT validation && rm -rf $OUT/validation
tail -30 $OUT/validate.log; cat $OUT/validate_summary.txt; date
