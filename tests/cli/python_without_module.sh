#!/usr/bin/env bash
# python_without_module.sh SCRIPTS_DIR RESULTS.json: the report scripts run with whichever python3
# is first on PATH (#!/usr/bin/env python3). Under one without matplotlib (a wrapper that starts
# this machine's python3 with -S: the standard library only, no site packages) each script
#   - still answers --help (exit 0),
#   - otherwise exits 1 with exactly one line on stderr naming matplotlib and how to get it
#     (apt install python3-matplotlib), no traceback, and creates no output folder.
set -u
scripts=$1; results=$2
real=$(command -v python3) || { echo "no python3 on PATH"; exit 1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
mkdir "$tmp/bin"
printf '#!/bin/sh\nexec %s -S "$@"\n' "$real" >"$tmp/bin/python3"
chmod +x "$tmp/bin/python3"
export PATH="$tmp/bin:$PATH"
python3 -c "import matplotlib" 2>/dev/null && { echo "the wrapper still imports matplotlib"; exit 1; }
status=0
check() {  # check NAME ARGS...: the script refuses with one line
  local name=$1; shift
  "$scripts/$name" --help >/dev/null 2>&1 || { echo "FAIL: $name --help under python3 -S"; status=1; }
  "$scripts/$name" "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  local msg="$name (exit $rc): $(cat "$tmp/err")"
  [ $rc -eq 1 ] || { echo "FAIL: exit code: $msg"; status=1; }
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || { echo "FAIL: not one line: $msg"; status=1; }
  grep -q "needs the Python module matplotlib" "$tmp/err" || { echo "FAIL: module not named: $msg"; status=1; }
  grep -q "apt install python3-matplotlib" "$tmp/err" || { echo "FAIL: no way to get it: $msg"; status=1; }
  grep -q "Traceback" "$tmp/err" && { echo "FAIL: traceback: $msg"; status=1; }
  [ -e "$tmp/report" ] && { echo "FAIL: $name created its output folder"; status=1; rm -rf "$tmp/report"; }
  return 0
}
check report.py "$results" --out "$tmp/report"
check scaling_report.py "$results" --out "$tmp/report"
mkdir "$tmp/validate"
check validate_plots.py "$tmp/validate" --out "$tmp/report"
[ $status -eq 0 ] && echo "OK: every script names the missing module in one line"
exit $status
