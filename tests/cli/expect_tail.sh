#!/usr/bin/env bash
# expect_tail.sh CODE REGEX -- COMMAND...
# For commands that print many lines on stderr (progress, validation messages): passes when
# COMMAND exits with CODE and its last line on stderr matches REGEX (extended).
set -u
code=$1; regex=$2; shift 2
[ "$1" = "--" ] && shift
err=$(mktemp)
"$@" >/dev/null 2>"$err"
rc=$?
last=$(tail -n 1 "$err")
status=0
if [ "$rc" -ne "$code" ]; then echo "exit code $rc, expected $code"; status=1; fi
if ! grep -qE -- "$regex" <<<"$last"; then echo "last line on stderr does not match: $regex"; status=1; fi
if [ $status -ne 0 ]; then echo "--- stderr (last 20 lines)"; tail -n 20 "$err"; fi
rm -f "$err"
exit $status
