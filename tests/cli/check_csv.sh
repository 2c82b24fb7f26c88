#!/usr/bin/env bash
# check_csv.sh [--expect REGEX]... [--csv FILE --header HEADER --rows N] -- COMMAND...
# Runs COMMAND and passes when it exits 0, its stdout+stderr matches every REGEX (extended), and,
# with --csv, FILE (removed before the run) starts with the line HEADER followed by exactly N
# rows, each with as many comma-separated fields as HEADER, every field a finite decimal number.
set -u
regexes=(); csv=""; header=""; rows=""
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  case $1 in
    --expect) regexes+=("$2"); shift 2 ;;
    --csv) csv=$2; shift 2 ;;
    --header) header=$2; shift 2 ;;
    --rows) rows=$2; shift 2 ;;
    *) echo "check_csv.sh: bad argument $1"; exit 99 ;;
  esac
done
shift
[ -n "$csv" ] && rm -f "$csv"
out=$(mktemp)
"$@" >"$out" 2>&1
rc=$?
status=0
if [ "$rc" -ne 0 ]; then echo "exit code $rc, expected 0"; status=1; fi
for r in "${regexes[@]}"; do
  if ! grep -qE -- "$r" "$out"; then echo "output does not match: $r"; status=1; fi
done
if [ -n "$csv" ]; then
  if [ ! -f "$csv" ]; then
    echo "no CSV written at $csv"; status=1
  elif ! awk -v header="$header" -v rows="$rows" '
      BEGIN { FS = ","; bad = 0; number = "^[-+]?([0-9]+[.]?[0-9]*|[.][0-9]+)([eE][-+]?[0-9]+)?$" }
      NR == 1 { if ($0 != header) { print "header is \"" $0 "\", expected \"" header "\""; bad = 1 }
                fields = split(header, unused, ","); next }
      NF != fields { if (bad < 5) print "row " NR - 1 " has " NF " fields, expected " fields; bad++; next }
      { for (i = 1; i <= NF; ++i) if ($i !~ number) { if (bad < 5) print "row " NR - 1 " field " i " is not a finite number: " $i; bad++ } }
      END { if (NR - 1 != rows) { print NR - 1 " rows, expected " rows; bad++ } exit bad > 0 }' "$csv"; then
    status=1
  fi
fi
if [ $status -ne 0 ]; then echo "--- output"; cat "$out"; fi
rm -f "$out"
[ -n "$csv" ] && [ $status -eq 0 ] && rm -f "$csv"
exit $status
