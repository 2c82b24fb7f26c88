#!/usr/bin/env bash
# install.sh BUILD_DIR RESULTS.json: `cmake --install` into a fresh prefix puts sph, sph-bench and
# the report scripts on PATH: bare `sph --version` and `sph-bench --version` name themselves, the
# version, commit and build type; each script link answers --help, and sph-report (run by Debian's
# python3 where it has matplotlib) writes a report from the installed copy, its helper modules
# found through the link.
set -u
build=$1; results=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
status=0
fail() { echo "FAIL: $*"; status=1; }
cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/log" 2>&1 || { cat "$tmp/log"; echo "FAIL: cmake --install"; exit 1; }
export PATH="$tmp/prefix/bin:$PATH"
version_re=' [0-9]+\.[0-9]+\.[0-9]+ \(commit ([0-9a-f]+(-dirty)?|unknown), [A-Za-z+]+ build\)$'
for program in sph sph-bench; do
  [ "$(command -v $program)" = "$tmp/prefix/bin/$program" ] || fail "$program is not the installed one on PATH"
  v=$($program --version) || fail "$program --version exited $?"
  echo "$v" | grep -qE "^$program$version_re" || fail "$program --version printed '$v'"
done
sph-bench --help | grep -q "^Usage: sph-bench" || fail "sph-bench --help does not name the program"
for link in sph-report sph-scaling-report sph-validate-plots sph-pass-report; do
  [ -x "$tmp/prefix/bin/$link" ] || { fail "$link not installed"; continue; }
  "$link" --help >/dev/null 2>"$tmp/err" || fail "$link --help: $(cat "$tmp/err")"
done
if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  /usr/bin/python3 "$tmp/prefix/bin/sph-report" "$results" --out "$tmp/report" 2>"$tmp/err" ||
    fail "installed sph-report: $(cat "$tmp/err")"
  [ -s "$tmp/report/report.md" ] || fail "installed sph-report wrote no report.md"
fi
[ $status -eq 0 ] && echo "OK: installed and on PATH"
exit $status
