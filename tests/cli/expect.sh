#!/usr/bin/env bash
# expect.sh CODE REGEX [--no-file PATH] -- COMMAND...
# Runs COMMAND; passes when it exits with CODE, its stderr+stdout matches REGEX (extended), it
# printed at most one line on stderr when CODE != 0, and (with --no-file) PATH does not exist
# afterwards (no partial result file).
set -u
code=$1; regex=$2; shift 2
nofile=""
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  case $1 in --no-file) nofile=$2; shift 2 ;; *) echo "expect.sh: bad argument $1"; exit 99 ;; esac
done
shift
out=$(mktemp); err=$(mktemp)
"$@" >"$out" 2>"$err"
rc=$?
status=0
if [ "$rc" -ne "$code" ]; then echo "exit code $rc, expected $code"; status=1; fi
if ! cat "$out" "$err" | grep -qE -- "$regex"; then echo "output does not match: $regex"; status=1; fi
if [ "$code" -ne 0 ] && [ "$(wc -l <"$err")" -gt 1 ]; then echo "more than one line on stderr"; status=1; fi
if [ -n "$nofile" ] && [ -e "$nofile" ]; then echo "file left behind: $nofile"; status=1; fi
if [ $status -ne 0 ]; then echo "--- stdout"; cat "$out"; echo "--- stderr"; cat "$err"; fi
rm -f "$out" "$err"
exit $status
